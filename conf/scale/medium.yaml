# @package _global_
# The experiment's size, by name (see conf/scale/default.yaml). Chapter 5 only: 500 generated grasps
# per object x grasp type, a tenth of the thesis' data (conf/sizes/chapter5.yaml); TOG refuses it.
scale: medium
