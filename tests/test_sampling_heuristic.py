"""The opposition heuristic places the object between the opposition points, one axis along them."""

import mujoco
import numpy as np
import pytest
import torch

from tensorsyn.hands import hand_model
from tensorsyn.sampling.heuristic import CHAPTER5_TYPES, OppositionHeuristic
from tensorsyn.rotations import hand_pose_in_world, quat_conj, quat_mul, quat_rotate


def _mujoco_points(hand, posture, names):
    """Contact-point positions from MuJoCo's own kinematics (independent of the torch FK)."""
    model = hand_model(hand)
    data = mujoco.MjData(model)
    for j, q in zip(hand.joints, hand.apply_coupling(torch.as_tensor(posture)).tolist()):
        data.qpos[model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j)]] = q
    mujoco.mj_kinematics(model, data)
    root = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, hand.root_body)
    r0, p0 = data.xmat[root].reshape(3, 3), data.xpos[root]
    out = []
    for n in names:
        cp = hand.contact_points[n]
        b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, cp.body)
        world = data.xpos[b] + data.xmat[b].reshape(3, 3) @ np.asarray(cp.pos)
        out.append(r0.T @ (world - p0))
    return np.array(out)


@pytest.mark.parametrize("grasp_type", ["tripod", "palmar_pinch"])
def test_midpoint_and_axis_alignment(shadow, grasp_type):
    posture = torch.zeros(shadow.n_joints, dtype=torch.float64)
    posture[shadow.joint_index("robot0:FFJ2")] = 0.9
    posture[shadow.joint_index("robot0:THJ4")] = 1.0
    posture[shadow.joint_index("robot0:THJ1")] = 0.4
    h = OppositionHeuristic(shadow)
    g = torch.Generator().manual_seed(0)
    n = 6
    axis = torch.arange(n) % 3
    place = h.place(posture.expand(n, -1), [grasp_type] * n, g, axis=axis)
    a, b = _mujoco_points(shadow, posture, shadow.grasp_type_specs[grasp_type].opposition)
    np.testing.assert_allclose(place.position.numpy(), np.tile((a + b) / 2, (n, 1)), atol=1e-6)
    u = (b - a) / np.linalg.norm(b - a)
    for k in range(n):
        e = torch.nn.functional.one_hot(axis[k], 3).double()
        mapped = quat_rotate(place.rotation[k], e).numpy()
        assert abs(abs(mapped @ u) - 1) < 1e-6  # the chosen canonical axis lies on the opposition axis
    # The spin about the axis is free (random): two placements of the same axis differ.
    assert not torch.allclose(place.rotation[0], place.rotation[3])
    assert torch.all(place.rotation[:, 0] >= 0)


def test_opposition_segments_follow_the_thesis(shadow):
    tip_pairs = {t: shadow.grasp_type_specs[t].opposition for t in CHAPTER5_TYPES}
    for t in ("tripod", "writing_tripod", "lateral_tripod", "tip_pinch"):
        assert tip_pairs[t] == ("th_tip", "ff_tip")
    for t in ("palmar_pinch", "parallel_extension"):
        assert tip_pairs[t] == ("th_tip", "ff_mid")


def test_unknown_grasp_type_is_a_clear_error(shadow):
    with pytest.raises(ValueError, match=r"grasp types of hand 'shadow'.*unknown \['power'\]; the known ones are"):
        OppositionHeuristic(shadow).place(torch.zeros(1, shadow.n_joints), ["power"], torch.Generator())


def test_side_widths(thesis_objects):
    box = thesis_objects["box_medium"]
    assert [box.width(k) for k in range(3)] == pytest.approx([0.025, 0.04, 0.06])
    cyl = thesis_objects["cylinder_small"]
    assert [cyl.width(k) for k in range(3)] == pytest.approx([0.02, 0.02, 0.04])
    # a named side's width is the width along its axis: one meaning of "width"
    assert (cyl.side_width("radial"), cyl.side_width("axial")) == (cyl.width(0), cyl.width(2))
    assert [box.side_width(s) for s in "xyz"] == [box.width(k) for k in range(3)]


def test_hand_pose_in_world_keeps_the_relative_transform():
    g = torch.Generator().manual_seed(3)
    q = torch.randn(5, 4, generator=g, dtype=torch.float64)
    q = q / q.norm(dim=-1, keepdim=True)
    p = torch.randn(5, 3, generator=g, dtype=torch.float64) * 0.05
    ow = torch.randn(5, 4, generator=g, dtype=torch.float64)
    ow = ow / ow.norm(dim=-1, keepdim=True)
    op = torch.randn(5, 3, generator=g, dtype=torch.float64)
    hp, hq = hand_pose_in_world(p, q, op, ow)
    # Object in the hand frame, recomputed from the two world poses, is the sampled grasp again.
    inv = quat_conj(hq)
    torch.testing.assert_close(quat_rotate(inv, op - hp), p)
    rel = quat_mul(inv, ow)
    assert torch.allclose((rel * q).sum(-1).abs(), torch.ones(5, dtype=torch.float64))
