# @package _global_
# Small defaults: TOG learns on 2 CPU cores in about 30 minutes; chapter 5 generates 48 grasps per
# object x grasp type (conf/sizes/chapter5.yaml reads `scale`).
scale: default
