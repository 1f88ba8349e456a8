"""The grasp dataset's schema: TensorDict keys, label vocabularies, units.

One grasp dataset is a TensorDict with batch size [n_grasps] and these entries (SI units, radians):

=================  ==============  ===========================================================
key                shape / dtype   meaning
=================  ==============  ===========================================================
posture            [n_joints] f32  commanded joint angles of the grasp, hand config's joint order
measured_posture   [n_joints] f32  joint angles measured at the end of the physics hold
start_posture      [n_joints] f32  joint angles the physics verification started from (the IK contact
                                   posture): replaying it with ``posture`` reproduces ``verified``
contact_posture    [n_joints] f32  joint angles in contact at the end of verification (after the hold,
                                   where the disturbance test and a regrasp start)
start_penetration  [] f32          deepest contact (hand-hand or hand-object) of the start state (m); the
                                   synthesizer keeps none deeper than ``verify.max_penetration``
directions_held    [] i64          disturbance directions (of 6: +-x, +-y, +-z of the hand) held
worst_displacement [] f32          largest object displacement over the six directions (m, capped)
grasp_type         [n_types] f32   one-hot over the manifest's ``grasp_types`` (the hand's vocabulary)
object_shape       [3] f32         one-hot over OBJECT_SHAPES
object_size        [] f32          size label: large 1.0, medium 0.5, small 0.0 (thesis 3.2.1)
side_size          [] f32          object width along the opposition axis (m)
grasp_size         [] f32          thumb-tip to index-tip distance of ``posture`` (m)
object_grasp_size  [] f32          thumb-tip to index-tip distance of ``measured_posture`` (m)
position           [3] f32         object centre in the hand frame (m)
rotation           [4] f32         object orientation in the hand frame, unit quaternion (w,x,y,z)
object_id          [] i64          index into the manifest's ``objects`` list
side_id            [] i64          index into that object's ``sides`` list
verified           [] bool         held in MuJoCo physics (close, gravity on, hold, six directions)
=================  ==============  ===========================================================

The grasp-type vocabulary is not fixed here: each hand declares its grasp types
(``hand.grasp_type_names``, from ``conf/hand/<hand>.yaml``) and a dataset's manifest records the
vocabulary of its one-hot. Object shapes and size labels are one fixed vocabulary for all hands.
"""

from __future__ import annotations

from typing import Sequence

import torch

from tensorsyn.objects import OBJECT_SHAPES, SIZE_LABELS  # the object vocabulary lives with the objects

POSTURE = "posture"
MEASURED_POSTURE = "measured_posture"
START_POSTURE = "start_posture"
CONTACT_POSTURE = "contact_posture"
START_PENETRATION = "start_penetration"
DIRECTIONS_HELD = "directions_held"
WORST_DISPLACEMENT = "worst_displacement"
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


def check_labels(labels: Sequence[str], vocabulary: Sequence[str], what: str) -> None:
    """Raise ``ValueError`` unless every label is in ``vocabulary``; ``what`` says whose labels
    (e.g. ``"dataset.grasp_types of hand 'adroit'"``)."""
    unknown = sorted(set(labels) - set(vocabulary))
    if unknown:
        raise ValueError(f"{what}: unknown {unknown}; the known ones are {list(vocabulary)}")


def one_hot(labels: Sequence[str], vocabulary: Sequence[str], what: str = "labels") -> torch.Tensor:
    """[len(labels), len(vocabulary)] float32 one-hot of ``labels`` over ``vocabulary`` (checked first)."""
    labels = list(labels)
    check_labels(labels, vocabulary, what)
    index = {name: i for i, name in enumerate(vocabulary)}
    return torch.nn.functional.one_hot(torch.tensor([index[n] for n in labels], dtype=torch.long),
                                       len(vocabulary)).float().reshape(len(labels), len(vocabulary))


def decode(one_hot_rows: torch.Tensor, vocabulary: Sequence[str]) -> list[str]:
    """The label of each one-hot row ([..., len(vocabulary)] -> flat list)."""
    if one_hot_rows.shape[-1] != len(vocabulary):
        raise ValueError(f"one-hot width {one_hot_rows.shape[-1]} does not match the {len(vocabulary)} labels {list(vocabulary)}")
    return [vocabulary[i] for i in one_hot_rows.reshape(-1, len(vocabulary)).argmax(-1).tolist()]
