# @package _global_
# The experiment's size, by name (see conf/scale/default.yaml): the thesis' sizes. Chapter 5: 5,000
# generated grasps per object x grasp type (conf/sizes/chapter5.yaml); TOG: conf/tog_sizes/paper.yaml.
scale: paper
