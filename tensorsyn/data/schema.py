"""The grasp dataset's schema: TensorDict keys, label vocabularies, units.

One grasp dataset is a TensorDict with batch size [n_grasps] and these entries (SI units, radians):

=================  ==============  ===========================================================
key                shape / dtype   meaning
=================  ==============  ===========================================================
posture            [n_joints] f32  commanded joint angles of the grasp, hand config's joint order
measured_posture   [n_joints] f32  joint angles measured at the end of the physics hold
grasp_type         [8] f32         one-hot over GRASP_TYPES
object_shape       [3] f32         one-hot over OBJECT_SHAPES
object_size        [] f32          size label: large 1.0, medium 0.5, small 0.0 (thesis 3.2.1)
side_size          [] f32          object width along the opposition axis (m)
grasp_size         [] f32          thumb-tip to index-tip distance of ``posture`` (m)
object_grasp_size  [] f32          thumb-tip to index-tip distance of ``measured_posture`` (m)
position           [3] f32         object centre in the hand frame (m)
rotation           [4] f32         object orientation in the hand frame, unit quaternion (w,x,y,z)
object_id          [] i64          index into the manifest's ``objects`` list
side_id            [] i64          index into that object's ``sides`` list
verified           [] bool         held in MuJoCo physics (close, gravity on, hold)
=================  ==============  ===========================================================
"""

from __future__ import annotations

GRASP_TYPES = (
    "tripod",
    "palmar_pinch",
    "lateral",
    "writing_tripod",
    "parallel_extension",
    "adduction_grip",
    "tip_pinch",
    "lateral_tripod",
)
OBJECT_SHAPES = ("sphere", "box", "cylinder")
SIZE_LABELS = {"small": 0.0, "medium": 0.5, "large": 1.0}

POSTURE = "posture"
MEASURED_POSTURE = "measured_posture"
GRASP_TYPE = "grasp_type"
OBJECT_SHAPE = "object_shape"
OBJECT_SIZE = "object_size"
SIDE_SIZE = "side_size"
GRASP_SIZE = "grasp_size"
OBJECT_GRASP_SIZE = "object_grasp_size"
POSITION = "position"
ROTATION = "rotation"
OBJECT_ID = "object_id"
SIDE_ID = "side_id"
VERIFIED = "verified"

# Keys a dataset must have; the rest are optional (a user's teleoperation CSV has no object pose).
REQUIRED_KEYS = (POSTURE, GRASP_TYPE, OBJECT_SHAPE, OBJECT_SIZE)
SCHEMA_VERSION = 1
