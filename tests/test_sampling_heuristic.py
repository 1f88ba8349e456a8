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


def _bundled_postures(hand, grasp_type, n):
    """The first n bundled grasps' postures of one type."""
    from tensorsyn.data import bundled_dataset_path, load_dataset, schema

    td, manifest = load_dataset(bundled_dataset_path(hand.name), hand)
    return td[td[schema.GRASP_TYPE][:, manifest["grasp_types"].index(grasp_type)].bool()][:n][schema.POSTURE].double()


def _opening(h, posture, grasp_type):
    opp = h.opposition_points(posture, [grasp_type] * len(posture))
    return (opp[:, 1] - opp[:, 0]).norm(dim=-1)


@pytest.mark.parametrize("grasp_type,object_name", [("tripod", "ball_small"), ("palmar_pinch", "ball_large")])
def test_faces_at_the_opposition_points_and_axis_alignment(shadow, thesis_objects, grasp_type, object_name):
    posture = _bundled_postures(shadow, grasp_type, 1)[0]
    h = OppositionHeuristic(shadow, open_fraction=0.3)
    g = torch.Generator().manual_seed(0)
    obj = thesis_objects[object_name]
    n = 6
    axis = torch.arange(n) % 3
    place = h.place(posture.expand(n, -1), [grasp_type] * n, [obj] * n, g, axis=axis)
    assert place.fits.all()
    # The opposition points where the object's faces are: one side width apart, the centre between
    # them, as MuJoCo's own kinematics puts them for the posture on the closing path at contact.
    a, b = place.opposition[:, 0].numpy(), place.opposition[:, 1].numpy()
    np.testing.assert_allclose(np.linalg.norm(b - a, axis=1), obj.width(0), atol=5e-4)
    np.testing.assert_allclose(place.position.numpy(), (a + b) / 2, atol=1e-9)
    lam = torch.linspace(0.3, 1.6, 1301, dtype=torch.float64)
    gap = h.opening(posture[None], [grasp_type], lam)[0]
    first = gap[: int(gap.argmin()) + 1]  # the first closing stretch, before the tips pass each other
    contact = h.along_path(posture, lam[(first - obj.width(0)).abs().argmin()])
    np.testing.assert_allclose(_mujoco_points(shadow, contact, shadow.grasp_type_specs[grasp_type].opposition),
                               place.opposition[0].numpy(), atol=2e-3)
    u = (b[0] - a[0]) / np.linalg.norm(b[0] - a[0])
    for k in range(n):
        e = torch.nn.functional.one_hot(axis[k], 3).double()
        mapped = quat_rotate(place.rotation[k], e).numpy()
        assert abs(abs(mapped @ u) - 1) < 1e-6  # the chosen canonical axis lies on the opposition axis
    # The command closes on past contact by the squeeze; the executor's open start clears the object.
    np.testing.assert_allclose(_opening(h, place.posture, grasp_type).numpy(), obj.width(0) - h.cfg.squeeze, atol=5e-4)
    assert (_opening(h, 0.7 * place.posture, grasp_type) >= obj.width(0) + h.cfg.clearance).all()
    # The spin about the axis is free (random): two placements of the same axis differ.
    assert not torch.allclose(place.rotation[0], place.rotation[3])
    assert torch.all(place.rotation[:, 0] >= 0)


def test_only_sides_that_fit_are_aligned(shadow, thesis_objects):
    """box_large is 3 x 5 x 8 cm; this palmar pinch's closing path opens 9 cm at most and closes to
    no less than about 3.5 cm: only the 5 cm side fits (3 - 0.5 cm is out of reach, 8 cm + clearance too)."""
    posture = _bundled_postures(shadow, "palmar_pinch", 1)[0]
    h = OppositionHeuristic(shadow, open_fraction=0.3)
    box = thesis_objects["box_large"]
    n = 30
    place = h.place(posture.expand(n, -1), ["palmar_pinch"] * n, [box] * n, torch.Generator().manual_seed(1))
    assert place.fits.all() and set(place.axis.tolist()) == {1}
    forced = h.place(posture.expand(2, -1), ["palmar_pinch"] * 2, [box] * 2, torch.Generator(), axis=torch.tensor([0, 2]))
    assert not forced.fits.any()


def test_placed_grasp_starts_clear_and_closes_on_the_object(shadow, thesis_objects, grasp_physics):
    """In MuJoCo: a bundled tripod posture opens wider than ball_small (3.2 vs 3.0 cm), so at its own
    midpoint the fingers never squeeze it; placed by the heuristic, the start state has no overlap
    and thumb and index both touch the ball at the end of the close."""
    from tensorsyn.sampling.execution import ExecutionConfig, GraspExecutor

    posture = _bundled_postures(shadow, "tripod", 4)
    ball = thesis_objects["ball_small"]
    h = OppositionHeuristic(shadow, open_fraction=0.3)
    assert (_opening(h, posture, "tripod") > ball.width(0)).all()
    place = h.place(posture, ["tripod"] * 4, [ball] * 4, torch.Generator().manual_seed(2))
    cfg = ExecutionConfig(shake_time=0.004, hold_time=0.004, timestep=0.004, nthread=1)
    with GraspExecutor(shadow, grasp_physics, cfg) as ex:
        r = ex.execute([ball] * 4, place.posture.numpy(), place.position.numpy(), place.rotation.numpy())
    digits = list(shadow.digits)
    assert (r.start_penetration < 1e-3).all(), r.start_penetration
    assert r.close_digits[:, digits.index("th")].all() and r.close_digits[:, digits.index("ff")].all(), r.close_digits


def test_opposition_segments_follow_the_thesis(shadow):
    tip_pairs = {t: shadow.grasp_type_specs[t].opposition for t in CHAPTER5_TYPES}
    for t in ("tripod", "writing_tripod", "lateral_tripod", "tip_pinch"):
        assert tip_pairs[t] == ("th_tip", "ff_tip")
    for t in ("palmar_pinch", "parallel_extension"):
        assert tip_pairs[t] == ("th_tip", "ff_mid")


def test_unknown_grasp_type_is_a_clear_error(shadow):
    with pytest.raises(ValueError, match=r"grasp types of hand 'shadow'.*unknown \['power'\]; the known ones are"):
        OppositionHeuristic(shadow, open_fraction=0.3).place(torch.zeros(1, shadow.n_joints), ["power"], [None],
                                                             torch.Generator())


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


class _FixedPrior:
    """Stands in for the posture prior: every draw decodes the same postures (one batch of n)."""

    latent_dim = 1

    def __init__(self, postures):
        self.postures = postures

    def decode(self, z, condition):
        return self.postures[: len(z)]


def test_placements_starting_inside_the_object_are_redrawn(shadow, thesis_objects, grasp_physics):
    """Palmar pinch opposes the thumb tip to the index middle segment, so on box_medium the thumb's
    distal segment of a placement whose side fits can still start inside the box; the generation's
    placement check (in the physics scene) redraws those, and every candidate it keeps starts clear."""
    from tensorsyn.sampling.execution import ExecutionConfig, GraspExecutor
    from tensorsyn.sampling.generation import heuristic_candidates

    posture = _bundled_postures(shadow, "palmar_pinch", 16)
    box = thesis_objects["box_medium"]
    h = OppositionHeuristic(shadow, open_fraction=0.3)
    with GraspExecutor(shadow, grasp_physics, ExecutionConfig(timestep=0.004, nthread=1)) as ex:
        place = h.place(posture, ["palmar_pinch"] * 16, [box] * 16, torch.Generator().manual_seed(0))
        overlap = ex.start_overlap([box] * 16, place.posture.numpy(), place.position.numpy(), place.rotation.numpy())
        assert place.fits.all() and (overlap > h.cfg.max_overlap).sum() >= 4, overlap
        kept, drawn, fitting = heuristic_candidates(_FixedPrior(posture), h, "palmar_pinch", 16,
                                                    torch.Generator().manual_seed(0), box, ex)
        overlap = ex.start_overlap([box] * 16, kept.posture.numpy(), kept.position.numpy(), kept.rotation.numpy())
    assert drawn > 16 and kept.fits.sum() == min(fitting, 16)
    assert (overlap[kept.fits.numpy()] <= h.cfg.max_overlap).all(), overlap
    assert (overlap[~kept.fits.numpy()] > h.cfg.max_overlap).all(), overlap


class _StubExecutor:
    """Physics that holds every grasp; ``overlap`` (m) is every start state's deepest overlap."""

    def __init__(self, overlap=0.0):
        self.overlap = overlap

    def start_overlap(self, objects, posture, position, quaternion):
        return np.full(len(objects), self.overlap)

    def execute(self, objects, posture, position, quaternion):
        from types import SimpleNamespace

        return SimpleNamespace(held=np.ones(len(objects), bool))


def test_heuristic_score_counts_unplaceable_draws_as_failures(shadow, thesis_objects):
    """box_large's 3 and 8 cm sides do not fit this palmar pinch's closing path (only the 5 cm side
    does): on the three sides the evaluation cycles through, the heuristic places one draw in three.
    Even when the physics holds all three, the score is 1/3 (not a redraw), and the fit-filtered
    variant is the success among the placeable draws. A start overlap above max_overlap: none placeable."""
    from tensorsyn.sampling.evaluation import evaluate_heuristic

    posture = _bundled_postures(shadow, "palmar_pinch", 1).expand(6, -1)
    h = OppositionHeuristic(shadow, open_fraction=0.3)
    args = (thesis_objects, ["box_large"], ["palmar_pinch"], 6, 0)
    table = evaluate_heuristic(_FixedPrior(posture), h, _StubExecutor(), *args)
    assert table["n"] == 6 and table["average"] == pytest.approx(100 / 3) and table["executed_held"] == 100
    assert table["fit_filter"]["placeable_share"] == pytest.approx(1 / 3)
    assert table["fit_filter"]["success"]["average"] == 100 and table["fit_filter"]["success"]["n"] == 2
    inside = evaluate_heuristic(_FixedPrior(posture), h, _StubExecutor(overlap=h.cfg.max_overlap + 1e-3), *args)
    assert inside["average"] == 0 and inside["fit_filter"]["success"] is None


def test_palm_spin_is_deterministic_and_faces_the_palm(shadow, thesis_objects):
    """spin=palm: the same placement whatever the generator; one of the object's two other canonical
    axes lies along the palm normal's part perpendicular to the aligned axis."""
    from tensorsyn.sampling.heuristic import HeuristicConfig

    posture = _bundled_postures(shadow, "tripod", 4)
    h = OppositionHeuristic(shadow, HeuristicConfig(spin="palm"), open_fraction=0.3)
    box = thesis_objects["box_medium"]
    a = h.place(posture, ["tripod"] * 4, [box] * 4, torch.Generator().manual_seed(0), axis=torch.tensor([0, 1, 2, 1]))
    b = h.place(posture, ["tripod"] * 4, [box] * 4, torch.Generator().manual_seed(9), axis=torch.tensor([0, 1, 2, 1]))
    torch.testing.assert_close(a.rotation, b.rotation)
    u = a.opposition[:, 1] - a.opposition[:, 0]
    u = u / u.norm(dim=-1, keepdim=True)
    normal = torch.tensor(shadow.palm_normal, dtype=torch.float64)
    target = normal - (u @ normal)[:, None] * u
    target = target / target.norm(dim=-1, keepdim=True)
    axes = quat_rotate(a.rotation[:, None, :].expand(-1, 3, -1), torch.eye(3, dtype=torch.float64).expand(4, -1, -1))
    along = (axes * u[:, None]).sum(-1).abs()
    assert torch.allclose(along[torch.arange(4), a.axis], torch.ones(4, dtype=torch.float64), atol=1e-6)
    facing = (axes * target[:, None]).sum(-1).abs().max(dim=1).values
    assert torch.allclose(facing, torch.ones(4, dtype=torch.float64), atol=1e-6)
    with pytest.raises(ValueError, match="heuristic.spin='up'"):
        HeuristicConfig(spin="up")
