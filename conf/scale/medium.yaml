# @package _global_
# Chapter 5 only (graspgen, sampler): 500 generated grasps per object x grasp type, a tenth of the
# thesis' data (conf/sizes/chapter5.yaml). TOG has no medium size: it runs its defaults.
scale: medium
