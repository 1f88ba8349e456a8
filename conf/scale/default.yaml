# @package _global_
# The experiment's size, by name; each launcher reads it its own way: chapter 5 (graspgen, sampler)
# picks its row of conf/sizes/chapter5.yaml (48 generated grasps per object x grasp type), TOG
# (launchers/tog.py) merges conf/tog_sizes/default.yaml (its own defaults: about 30 minutes on 2 CPU cores).
scale: default
