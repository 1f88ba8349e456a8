# The thesis-like set (3.2.3: 16 grasps of the box on its large side): every grasp type the dataset
# has there, taken round-robin over types. Includes the adduction grip (no thumb), whose pairs no
# method completes in this world (docs/usage/chapter3.md, "The grasp set").
_target_: tensorsyn.regrasp.grasps.GraspSet
object: box_large        # the thesis' box, grasped on its large side: side x = the opposition
side: x                  # across its 3 cm width, fingers on its two largest faces (5 x 8 cm)
grasp_types: null        # null: every type the dataset has on this side
n_grasps: 16
selection: round_robin   # round_robin: types in turn (dataset order within a type) | dataset_order
