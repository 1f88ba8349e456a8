# The default regrasp set: 16 grasps of the thesis' box on its large side, round-robin over the
# thumb-opposed types the dataset has there (the adduction grip, object between index and middle
# finger, is left out: docs/usage/chapter3.md, "The grasp set", says why this is a fair stand-in for the thesis' 16).
_target_: tensorsyn.regrasp.grasps.GraspSet
object: box_large        # the thesis' box, grasped on its large side: side x = the opposition
side: x                  # across its 3 cm width, fingers on its two largest faces (5 x 8 cm)
grasp_types: [palmar_pinch, lateral, writing_tripod, lateral_tripod, tripod, tip_pinch]
n_grasps: 16
selection: round_robin   # round_robin: types in turn (dataset order within a type) | dataset_order
