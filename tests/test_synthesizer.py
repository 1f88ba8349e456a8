"""Grasp synthesis and its physics verification (MuJoCo rollouts with gravity and contacts)."""

import numpy as np
import pytest
import torch

from tensorsyn.data import bundled_dataset_path, dataset_fingerprint, load_dataset, save_dataset
from tensorsyn.data import schema
from tensorsyn.data.synthesizer import SynthesisConfig, dataset_manifest, synthesize
from tensorsyn.data.verify import GraspVerifier, VerifyConfig
from tensorsyn.objects import ObjectSet
from tensorsyn.rotations import canonical, matrix_to_quat

IDLE_STD_MEDIAN, CELL_STD_MAX = 4.0, 3.0  # degrees
SMALL = dict(grasps_per_cell=2, habits=4, grasp_types=["tip_pinch", "lateral"], objects=["box_small", "cylinder_small"])


@pytest.fixture(scope="module")
def small_run(shadow, thesis_objects, grasp_physics):
    cfg = SynthesisConfig(**SMALL)
    return synthesize(shadow, thesis_objects, grasp_physics, cfg, seed=0, progress=False)


def _held_grasp(td):
    assert td[schema.VERIFIED].any(), "the small synthesis run produced no verified grasp"
    return td[td[schema.VERIFIED]][0]


def _verify(shadow, objects, physics, grasp, posture, command, position, **config):
    spec = objects[objects.names()[int(grasp[schema.OBJECT_ID])]]
    gtype = schema.decode(grasp[schema.GRASP_TYPE], shadow.grasp_type_names)[0]
    with GraspVerifier(shadow, physics, VerifyConfig(**config)) as verifier:
        return verifier.verify([spec], [gtype], posture[None].double().numpy(), command[None].double().numpy(),
                               position[None].double().numpy(), grasp[schema.ROTATION][None].double().numpy())


def _failed(result):
    """The checks (``VERIFY_CHECKS``) the one verified grasp of ``result`` failed."""
    from tensorsyn.data.verify import VERIFY_CHECKS

    assert result.held[0] == result.checks[0].all()
    return [k for k, ok in zip(VERIFY_CHECKS, result.checks[0]) if not ok]


def test_small_synthesis_mostly_verifies(small_run):
    td, report = small_run
    assert report.n_candidates == len(td) > 0
    assert report.n_verified == int(td[schema.VERIFIED].sum())
    assert report.n_verified >= 0.5 * report.n_candidates


def test_yield_table_counts_match_the_dataset(small_run, shadow, thesis_objects):
    """Per type x object x side: the dataset's rows and verified grasps; habits, then repeats of a held one, tried."""
    td, report = small_run
    types = schema.decode(td[schema.GRASP_TYPE], shadow.grasp_type_names)
    names = thesis_objects.names()
    cell_of = [(t, names[int(o)], thesis_objects[names[int(o)]].sides[int(s)])
               for t, o, s in zip(types, td[schema.OBJECT_ID], td[schema.SIDE_ID])]
    assert len(report.cells) == 10  # 2 types x (3 box sides + 2 cylinder sides)
    for c in report.cells:
        rows = [i for i, cell in enumerate(cell_of) if cell == (c.grasp_type, c.object, c.side)]
        assert c.candidates == len(rows) and c.verified == int(td[schema.VERIFIED][rows].sum()), c
        assert c.tried == SMALL["habits"] + (SMALL["grasps_per_cell"] - 1 if c.candidates else 0), c
        assert c.candidates <= c.ik_feasible <= c.tried and c.simulated >= min(1, c.ik_feasible), c
    assert sum(c.candidates for c in report.cells) == len(td) == report.n_candidates


def test_recorded_fields_are_consistent(small_run, shadow):
    from tensorsyn.hands import HandKinematics

    td, _ = small_run
    fk = HandKinematics(shadow)
    torch.testing.assert_close(td[schema.GRASP_SIZE], fk.grasp_size(td[schema.POSTURE].double()).float())
    torch.testing.assert_close(td[schema.ROTATION].norm(dim=-1), torch.ones(len(td)), atol=1e-5, rtol=0)
    assert set(td[schema.OBJECT_SIZE].tolist()) == {0.0}  # both objects are the small ones
    torch.testing.assert_close(td[schema.CONTACT_POSTURE], td[schema.MEASURED_POSTURE])
    assert not torch.equal(td[schema.START_POSTURE], td[schema.CONTACT_POSTURE])  # the fingers moved
    # verified = the gravity hold and all six disturbance directions
    assert (td[schema.DIRECTIONS_HELD][td[schema.VERIFIED]] == 6).all()
    assert (td[schema.DIRECTIONS_HELD][~td[schema.VERIFIED]] < 6).all()
    assert (td[schema.WORST_DISPLACEMENT] <= 0.05).all()


def test_verification_keeps_a_held_grasp(small_run, shadow, thesis_objects, grasp_physics):
    g = _held_grasp(small_run[0])
    # Start in the stored start posture and command the recorded (squeezing) one: the same verdict.
    result = _verify(shadow, thesis_objects, grasp_physics, g, g[schema.START_POSTURE], g[schema.POSTURE], g[schema.POSITION])
    assert result.held[0] and result.drift[0] < 0.02 and result.directions_held[0] == 6


def test_six_direction_disturbance_separates_light_and_heavy_loads(small_run, shadow, thesis_objects, grasp_physics):
    """A held grasp holds a tiny load in all six directions; a load of 50 N pulls it out in all six
    (not verified: the verdict needs all six; the flying object's displacement is capped); without
    the disturbance phase nothing is recorded and the hold verdict is unchanged."""
    from tensorsyn.data.verify import DISPLACEMENT_CAP

    g = _held_grasp(small_run[0])
    args = (shadow, thesis_objects, grasp_physics, g, g[schema.START_POSTURE], g[schema.POSTURE], g[schema.POSITION])
    off, light = _verify(*args, disturb_time=0.0), _verify(*args, disturb_time=0.5, disturb_load=1e-3)
    heavy = _verify(*args, disturb_time=0.5, disturb_load=50.0)
    assert off.directions_held is None and off.held[0] and light.held[0]
    assert light.directions_held[0] == 6 and light.worst_displacement[0] < 0.005
    assert heavy.directions_held[0] == 0 and not heavy.held[0]
    assert _failed(heavy) == ["disturbance"] and _failed(light) == [] and _failed(off) == []
    assert 0.02 < heavy.worst_displacement[0] <= DISPLACEMENT_CAP


def test_verification_rejects_an_open_hand(small_run, shadow, thesis_objects, grasp_physics):
    g = _held_grasp(small_run[0])
    open_hand = torch.zeros(shadow.n_joints)
    result = _verify(shadow, thesis_objects, grasp_physics, g, open_hand, open_hand, g[schema.POSITION])
    assert not result.held[0]
    assert result.drift[0] > 0.02  # it fell


def test_verification_rejects_grasp_whose_contact_segments_miss(small_run, shadow, thesis_objects, grasp_physics):
    """Object moved 4 cm towards the palm: the fingers close on air, the designated pads never touch."""
    g = _held_grasp(small_run[0])
    shifted = g[schema.POSITION] + torch.tensor([0.0, -0.04, -0.02])
    result = _verify(shadow, thesis_objects, grasp_physics, g, g[schema.MEASURED_POSTURE], g[schema.POSTURE], shifted)
    assert not result.held[0]
    assert not result.contacts_ok[0] and "contacts" in _failed(result)


def test_verification_prechecks_the_start_penetration(small_run, shadow, thesis_objects, grasp_physics):
    """A held grasp whose start state penetrates deeper than ``max_penetration`` fails before any
    simulation; the same grasp under a looser bound holds; the start's deepest contact is recorded.
    The squeezing commanded posture as the start sinks the pads into the object: a deep penetration."""
    g = _held_grasp(small_run[0])
    args = (shadow, thesis_objects, grasp_physics, g, g[schema.POSTURE], g[schema.POSTURE], g[schema.POSITION])
    loose, strict = _verify(*args, max_penetration=1.0), _verify(*args, max_penetration=0.001)
    assert 0.001 < loose.penetration[0] == strict.penetration[0] < 1.0
    assert loose.held[0] and not strict.held[0]
    assert _failed(strict) == ["start_penetration"] and _failed(loose) == []


def test_same_seed_regenerates_bit_for_bit(small_run, shadow, thesis_objects, grasp_physics, tmp_path):
    td, report = small_run
    again, _ = synthesize(shadow, thesis_objects, grasp_physics, SynthesisConfig(**SMALL), seed=0, progress=False)
    assert dataset_fingerprint(again) == dataset_fingerprint(td)
    other, _ = synthesize(shadow, thesis_objects, grasp_physics, SynthesisConfig(**SMALL), seed=1, progress=False)
    assert dataset_fingerprint(other) != dataset_fingerprint(td)
    manifest = dataset_manifest(shadow, thesis_objects, grasp_physics, SynthesisConfig(**SMALL), 0, report)
    loaded, m = load_dataset(save_dataset(td, tmp_path / "ds", manifest), shadow)
    assert dataset_fingerprint(loaded) == dataset_fingerprint(td) and m["seed"] == 0


def test_impossible_combination_is_reported_not_forced(shadow, grasp_physics):
    """An adduction grip (object between index and middle finger) on a 14 cm ball cannot be formed."""
    objects = ObjectSet({"huge_ball": {"shape": "sphere", "size": [0.07], "size_label": "large", "mass": 0.1}})
    cfg = SynthesisConfig(grasps_per_cell=1, attempts_per_grasp=1, grasp_types=["adduction_grip", "tip_pinch"])
    with pytest.raises(RuntimeError, match="no cell produced a grasp"):
        synthesize(shadow, objects, grasp_physics, cfg, seed=0, progress=False)


def test_a_cells_grasps_are_repeats_of_one_held_habit(small_run, shadow):
    """Every cell's first grasp is its habit, which held in physics; its repeats differ from it by a
    person's repeat-to-repeat variation (a few degrees per joint), not across the joint ranges."""
    td, report = small_run
    cell = td[schema.OBJECT_ID] * 10 + td[schema.SIDE_ID] + 100 * td[schema.GRASP_TYPE].argmax(-1)
    firsts = [int(torch.nonzero(cell == c)[0]) for c in cell.unique()]
    assert td[schema.VERIFIED][firsts].all()
    q = torch.rad2deg(td[schema.POSTURE])
    repeats = [(i, j) for i in firsts for j in torch.nonzero(cell == cell[i]).flatten().tolist() if j != i]
    assert repeats, "no cell has a repeat"
    for i, j in repeats:
        assert (q[i] - q[j]).abs().max() < 20 and (q[i] - q[j]).abs().mean() < 4, (i, j)


def test_bundled_grasps_are_human_like(shadow):
    """Within a grasp type the idle fingers keep the type's pose (small noise), and within an object x
    side cell the postures vary by a few degrees (the synthesizer before the operator model, generator
    precision-synth-3: idle-finger joint std median 6.7-8.6 degrees per type, 3.5-5.8 within a cell)."""
    from tensorsyn.synergy.report import dataset_spread

    td, _ = load_dataset(bundled_dataset_path(shadow.name), shadow)
    stats, _ = dataset_spread(td[td[schema.VERIFIED]], shadow, shadow.grasp_type_names)
    for row in stats["per_type"]:
        assert row["idle_joint_std_median"] < IDLE_STD_MEDIAN and row["within_cell_std_mean"] < CELL_STD_MAX, row


def test_bad_habit_count_names_the_field():
    with pytest.raises(ValueError, match="dataset.habits"):
        SynthesisConfig(habits=0)


def test_quaternions_are_in_the_upper_hemisphere():
    rot = torch.tensor([[[-1.0, 0, 0], [0, -1.0, 0], [0, 0, 1.0]]]).numpy()
    q = canonical(matrix_to_quat(rot))
    assert q[0, 0] >= 0 and np.isclose(np.linalg.norm(q), 1.0)
