"""The grasp-size controller against hand-computed equations 4.1-4.3 and the release logic of 4.2.2."""

from __future__ import annotations

import math

import pytest
import torch

from tensorsyn.control import GRASP, RELEASE, GraspSizeController
from tensorsyn.control.keys import (ARMED, F_HIGH, F_LOW, F_NORMAL, F_TANGENTIAL, FAULT, FINGERTIP_FORCE,
                                    FINGERTIP_ROTATION, GRASP_SIZE, GRASP_STATE, RELEASE_ENABLED)
from tensorsyn.synergy.keys import SYNERGY_Z

N_TIPS, TIPS = 5, [0, 1, 2]
PARAMS = dict(f_offset=0.05, gain=2.0, K=0.002, width=0.1, alpha_tangential=0.7, alpha_normal=0.5,
              g_min=0.02, g_max=0.08, release_min_force=0.005, arm_samples=3)


def controller(**kw) -> GraspSizeController:
    return GraspSizeController(n_tips=N_TIPS, tips=TIPS, **{**PARAMS, **kw})


def step(ctrl, td, forces, rot=None):
    """Feed one reading: ``forces`` [n_tips, 3] in fingertip frames; fingertip frames = world unless ``rot``."""
    td.set(FINGERTIP_FORCE, torch.as_tensor(forces, dtype=torch.float64))
    td.set(FINGERTIP_ROTATION, torch.eye(3, dtype=torch.float64).expand(N_TIPS, 3, 3) if rot is None else rot)
    return ctrl(td)


def reading(normal: float, tangential=(0.0, 0.0)) -> torch.Tensor:
    f = torch.zeros(N_TIPS, 3, dtype=torch.float64)
    f[TIPS, 0], f[TIPS, 1], f[TIPS, 2] = tangential[0], tangential[1], normal
    f[3:, :] = 7.0  # fingertips outside the grasp type must be ignored
    return f


def test_grasp_update_is_eqs_4_1_and_4_2_with_filters():
    ctrl = controller(release=False)
    td = ctrl.reset()
    assert float(td[GRASP_SIZE]) == PARAMS["g_max"] and int(td[GRASP_STATE]) == GRASP
    seq = [(0.0, (0.0, 0.0)), (0.02, (0.03, 0.04)), (0.4, (0.03, 0.04)), (0.3, (0.06, 0.08)), (0.9, (0.0, 0.1)),
           (0.22, (0.06, 0.08)), (0.26, (0.06, 0.08))]
    ft = fn = 0.0
    g = PARAMS["g_max"]
    for normal, tang in seq:
        ft = 0.7 * len(TIPS) * math.hypot(*tang) + 0.3 * ft  # the sum over the grasp's tips (frames = world)
        fn = 0.5 * normal + 0.5 * fn
        low = 2.0 * ft + 0.05
        high = low + 0.1
        if fn < low:
            g -= 0.002 * (low - fn)
        elif fn > high:
            g += 0.002 * (fn - high)
        g = min(max(g, 0.02), 0.08)
        td = step(ctrl, td, reading(normal, tang))
        assert float(td[F_TANGENTIAL]) == pytest.approx(ft, abs=1e-12)
        assert float(td[F_NORMAL]) == pytest.approx(fn, abs=1e-12)
        assert float(td[F_LOW]) == pytest.approx(low, abs=1e-12) and float(td[F_HIGH]) == pytest.approx(high, abs=1e-12)
        assert float(td[GRASP_SIZE]) == pytest.approx(g, abs=1e-12)


def test_dead_band_holds_the_grasp_size_and_the_sides_move_it():
    ctrl = controller(release=False, alpha_normal=1.0, alpha_tangential=1.0)
    for normal, sign in ((0.10, 0), (0.149, 0), (0.051, 0), (0.03, -1), (0.2, +1)):
        td = ctrl.reset(grasp_size=0.05)
        td = step(ctrl, td, reading(normal))  # f_t = 0: thresholds 0.05 and 0.15
        dg = float(td[GRASP_SIZE]) - 0.05
        assert math.copysign(1, dg) == sign if sign else dg == 0.0, (normal, dg)
    td = step(ctrl, ctrl.reset(grasp_size=0.05), reading(0.03))
    assert float(td[GRASP_SIZE]) == pytest.approx(0.05 - 0.002 * 0.02)  # proportional to df_low
    td = step(ctrl, ctrl.reset(grasp_size=0.05), reading(0.2))
    assert float(td[GRASP_SIZE]) == pytest.approx(0.05 + 0.002 * 0.05)  # proportional to f_n - f_high


def test_clamping_holds_at_both_bounds():
    ctrl = controller(release=False, K=1.0)
    td = ctrl.reset()
    for _ in range(5):
        td = step(ctrl, td, reading(0.0, (1.0, 0.0)))  # far below the threshold: close hard
        assert float(td[GRASP_SIZE]) == PARAMS["g_min"]
    for _ in range(5):
        td = step(ctrl, td, reading(50.0))  # far above: open hard
        assert float(td[GRASP_SIZE]) == PARAMS["g_max"]


def world_tangent(angle_deg: float, magnitude: float = 0.5) -> torch.Tensor:
    """A reading whose net world tangential force makes ``angle_deg`` with gravity (-z), in the x-z plane."""
    a = math.radians(angle_deg)
    f = torch.zeros(N_TIPS, 3, dtype=torch.float64)
    # fingertip frames rotated so their x axis is world z and y is world x: tangential (x, y) spans world z-x
    f[TIPS, 0] = -magnitude * math.cos(a) / len(TIPS)
    f[TIPS, 1] = magnitude * math.sin(a) / len(TIPS)
    f[TIPS, 2] = 0.3
    return f


ROT = torch.tensor([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]], dtype=torch.float64).expand(N_TIPS, 3, 3)



def releases_strictly_above_90_degrees(ctrl, td, angles_held) -> None:
    """At each of ``angles_held`` (deg to gravity) the grasp holds; at 90.2 it releases, for good."""
    for angle in angles_held:
        td = step(ctrl, td, world_tangent(angle), ROT)
        assert int(td[GRASP_STATE]) == GRASP, angle
    td = step(ctrl, td, world_tangent(90.2), ROT)
    assert int(td[GRASP_STATE]) == RELEASE
    td = step(ctrl, td, world_tangent(0.0), ROT)  # no way back
    assert int(td[GRASP_STATE]) == RELEASE


def test_tangential_release_test_switches_strictly_above_90_degrees():
    """The thesis' test (the default): the net world tangential force's angle with gravity, on every
    enabled sample, no arming; disabled samples (the hand still closing) never switch."""
    ctrl = controller(alpha_tangential=1.0)
    assert ctrl.release_test == "tangential"
    td = ctrl.reset()
    td.set(RELEASE_ENABLED, torch.tensor(False))
    td = step(ctrl, td, world_tangent(120.0), ROT)
    assert int(td[GRASP_STATE]) == GRASP
    td.set(RELEASE_ENABLED, torch.tensor(True))
    releases_strictly_above_90_degrees(ctrl, td, (0.0, 60.0, 89.0, 89.99, 90.0))


def test_net_release_test_switches_strictly_above_90_degrees_after_arming():
    ctrl = controller(alpha_tangential=1.0, release_test="net")
    td = ctrl.reset()
    td = step(ctrl, td, world_tangent(120.0), ROT)  # upward but never loaded: not armed, stays in GRASP
    assert int(td[GRASP_STATE]) == GRASP and not bool(td[ARMED])
    for _ in range(3):
        td = step(ctrl, td, world_tangent(10.0), ROT)  # carrying a load along gravity: arms
    assert bool(td[ARMED]) and int(td[GRASP_STATE]) == GRASP
    releases_strictly_above_90_degrees(ctrl, td, (60.0, 89.0, 89.99, 90.0))
    with pytest.raises(ValueError, match="release_test='angle'"):
        controller(release_test="angle")


def tilted(phi_deg: float) -> torch.Tensor:
    """Fingertip frames turned by ``phi_deg`` about world y: local x -> (cos, 0, -sin), local z (the pad normal) -> (sin, 0, cos)."""
    c, s = math.cos(math.radians(phi_deg)), math.sin(math.radians(phi_deg))
    return torch.tensor([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]], dtype=torch.float64).expand(N_TIPS, 3, 3)


def test_the_two_release_tests_disagree_where_normal_forces_oppose_the_tangential_load():
    """Pads tilted 60 degrees under the prop, each pressing 1 N along its normal and carrying 0.1 N
    of friction along its frame's x: the net tangential force points down (angle 30 deg: keep
    grasping) while the net force, normals included, points up (angle 114 deg: release). With the
    pads turned 240 degrees the readings swap. Each test switches on exactly one of the two."""
    force = torch.zeros(N_TIPS, 3, dtype=torch.float64)
    force[TIPS, 0], force[TIPS, 2] = 0.1, 1.0

    def final_state(test: str, rot: torch.Tensor) -> int:
        ctrl = controller(alpha_tangential=1.0, release_test=test)
        td = ctrl.reset()
        for _ in range(3):  # arms the net test: a load along gravity (both tests read it as one)
            td = step(ctrl, td, world_tangent(10.0), ROT)
        assert int(td[GRASP_STATE]) == GRASP
        return int(step(ctrl, td, force, rot)[GRASP_STATE])

    assert final_state("tangential", tilted(60.0)) == GRASP and final_state("net", tilted(60.0)) == RELEASE
    assert final_state("tangential", tilted(240.0)) == RELEASE and final_state("net", tilted(240.0)) == GRASP


def test_release_grows_the_grasp_size_by_eq_4_3_and_stops_at_zero_force():
    ctrl = controller(alpha_tangential=1.0)
    td = ctrl.reset(grasp_size=0.04)
    for _ in range(3):
        td = step(ctrl, td, world_tangent(0.0), ROT)
    td = step(ctrl, td, world_tangent(150.0), ROT)
    assert int(td[GRASP_STATE]) == RELEASE
    g, fn = float(td[GRASP_SIZE]), float(td[F_NORMAL])
    td = step(ctrl, td, world_tangent(150.0), ROT)
    fn_next = 0.5 * 0.3 + 0.5 * fn
    assert float(td[GRASP_SIZE]) == pytest.approx(g + 0.002 * fn_next, abs=1e-12)
    free = torch.zeros(N_TIPS, 3, dtype=torch.float64)
    for _ in range(60):
        td = step(ctrl, td, free, ROT)
    g_free = float(td[GRASP_SIZE])
    td = step(ctrl, td, free, ROT)
    assert float(td[GRASP_SIZE]) - g_free < 1e-15  # no normal force: the hand stops opening


def test_nan_or_missing_fingertip_is_a_clear_error():
    ctrl = controller()
    bad = reading(0.2)
    bad[1, 2] = float("nan")
    with pytest.raises(ValueError, match=r"non-finite reading at fingertip indices \[1\]"):
        step(ctrl, ctrl.reset(), bad)
    with pytest.raises(ValueError, match="a fingertip is missing"):
        step(ctrl, ctrl.reset(), reading(0.2)[:4])


def test_nan_with_hold_policy_freezes_the_state():
    ctrl = controller(on_fault="hold")
    td = step(ctrl, ctrl.reset(), reading(0.01, (0.1, 0.0)))
    before = {k: td[k].clone() for k in (GRASP_SIZE, GRASP_STATE, F_NORMAL, F_TANGENTIAL)}
    bad = reading(0.2)
    bad[0] = float("inf")
    td = step(ctrl, td, bad)
    assert bool(td[FAULT])
    for k, v in before.items():
        assert torch.equal(td[k], v), k
    td = step(ctrl, td, reading(0.01, (0.1, 0.0)))
    assert not bool(td[FAULT]) and float(td[GRASP_SIZE]) < float(before[GRASP_SIZE])


def test_batched_rows_are_independent():
    ctrl = controller(release=False)
    td = ctrl.reset(batch_size=[2])
    f = torch.stack([reading(0.0), reading(5.0)])
    td.set(FINGERTIP_FORCE, f)
    td.set(FINGERTIP_ROTATION, torch.eye(3, dtype=torch.float64).expand(2, N_TIPS, 3, 3))
    td = ctrl(td)
    g = td[GRASP_SIZE]
    assert g[0] < PARAMS["g_max"] and g[1] == PARAMS["g_max"]


@pytest.mark.parametrize("bad", [dict(tips=[7]), dict(g_min=0.1), dict(K=0.0), dict(on_fault="ignore"), dict(alpha_normal=0.0)])
def test_bad_parameters_are_rejected(bad):
    kw = {**PARAMS, **bad}
    tips = kw.pop("tips", TIPS)
    with pytest.raises(ValueError):
        GraspSizeController(n_tips=N_TIPS, tips=tips, **kw)


@pytest.fixture(scope="module")
def policy_parts(shadow, one_thread):
    from tensorsyn.data import bundled_dataset_path, load_dataset
    from tensorsyn.synergy import CVAE

    td, _ = load_dataset(bundled_dataset_path(shadow.name), shadow)
    model = CVAE(shadow, latent_dim=2, condition_keys=["grasp_type", "grasp_size"], epochs=3).fit(td, seed=0, progress=False)
    return model


@pytest.mark.parametrize("on_fault", ["error", "hold"])
def test_policy_never_sends_a_nan_posture(shadow, policy_parts, on_fault):
    from tensorsyn.control import SynergyForcePolicy
    from tensorsyn.control.keys import POSTURE

    ctrl = controller(on_fault=on_fault)
    policy = SynergyForcePolicy(policy_parts, ctrl, "tripod", shadow.grasp_type_names, on_fault=on_fault, aperture=False)
    td = policy.reset(policy.sample_prior(1, torch.Generator().manual_seed(0)), torch.tensor([0.06]))
    td = policy(step_input(td, reading(0.01)[None]))
    good = td[POSTURE].clone()
    assert torch.isfinite(good).all()
    bad = reading(0.01)[None]
    bad[0, 2, 0] = float("nan")
    if on_fault == "error":
        with pytest.raises(ValueError, match="non-finite"):
            policy(step_input(td, bad))
    else:
        td = policy(step_input(td, bad))
        assert torch.equal(td[POSTURE], good) and bool(td[FAULT])


def step_input(td, forces):
    td.set(FINGERTIP_FORCE, forces)
    td.set(FINGERTIP_ROTATION, torch.eye(3, dtype=torch.float64).expand(*forces.shape[:-1], 3, 3))
    return td


def test_policy_needs_grasp_size_conditioning(shadow, policy_parts):
    from tensorsyn.control import SynergyForcePolicy
    from tensorsyn.synergy import CVAE

    with pytest.raises(ValueError, match="grasp_type,grasp_size"):
        SynergyForcePolicy(CVAE(shadow, condition_keys=["object_shape"]), None, "tripod", shadow.grasp_type_names, hand=shadow)
    with pytest.raises(ValueError, match="grasp_type='grip'"):
        SynergyForcePolicy(policy_parts, None, "grip", shadow.grasp_type_names, hand=shadow)


def test_tangential_sum_on_hand_written_readings():
    """f_t (thesis 4.3.2) is the norm of the world-frame vector sum of the grasp fingertips'
    tangential forces: squeeze friction that cancels between the thumb and the fingers reads zero,
    three fingertips each carrying 0.3 N along world -y read 0.9 N (``mean``, the Figure 4.7
    legend's average: 0.3 N, a third), and fingertips outside the grasp type are ignored."""
    squeeze = torch.zeros(N_TIPS, 3, dtype=torch.float64)
    squeeze[TIPS, 2] = 1.0
    squeeze[0, 0], squeeze[1, 0], squeeze[2, 0] = 0.4, -0.2, -0.2  # cancel in the sum
    rot = torch.eye(3, dtype=torch.float64).expand(N_TIPS, 3, 3).clone()
    rot[0] = torch.diag(torch.tensor([1.0, -1.0, -1.0], dtype=torch.float64))  # thumb faces the fingers
    squeeze[0, 2] = 2.0  # thumb normal = sum of the fingers' normals, opposite
    squeeze[3:] = 5.0  # not in the grasp
    total, mean = controller(release=False, alpha_tangential=1.0), controller(release=False, alpha_tangential=1.0, tangential="mean")
    assert abs(float(step(total, total.reset(), squeeze, rot)[F_TANGENTIAL])) < 1e-12
    assert abs(float(step(mean, mean.reset(), squeeze, rot)[F_TANGENTIAL])) < 1e-12
    loaded = squeeze.clone()
    loaded[0, 1], loaded[1, 1], loaded[2, 1] = 0.3, -0.3, -0.3  # each tip carries 0.3 N along world -y
    assert math.isclose(float(step(total, total.reset(), loaded, rot)[F_TANGENTIAL]), 0.9, rel_tol=1e-9)
    assert math.isclose(float(step(mean, mean.reset(), loaded, rot)[F_TANGENTIAL]), 0.3, rel_tol=1e-9)
    per_tip = torch.zeros(N_TIPS, 3, dtype=torch.float64)
    per_tip[TIPS, 0], per_tip[TIPS, 1] = 0.3, 0.4  # identical frames: 3 x 0.5 N
    assert math.isclose(float(step(total, total.reset(), per_tip)[F_TANGENTIAL]), 1.5, rel_tol=1e-9)
    assert math.isclose(float(step(mean, mean.reset(), per_tip)[F_TANGENTIAL]), 0.5, rel_tol=1e-9)
    with pytest.raises(ValueError, match="tangential='load'"):
        controller(tangential="load")


def test_policy_aperture_commands_fingertip_distance(shadow, policy_parts):
    """With aperture the commanded grasp size is the decoded posture's fingertip distance, row by
    row of a batch of episodes (one latent point each); a model that ignores its grasp-size
    condition (3 epochs) is refused."""
    from tensorsyn.control import SynergyForcePolicy
    from tensorsyn.control.keys import POSTURE
    from tensorsyn.data import bundled_dataset_path, load_dataset
    from tensorsyn.hands import HandKinematics
    from tensorsyn.synergy import CVAE

    gen = torch.Generator().manual_seed(0)
    weak = SynergyForcePolicy(policy_parts, None, "tripod", shadow.grasp_type_names, hand=shadow)
    with pytest.raises(ValueError, match="ignores"):
        weak.reset(weak.sample_prior(1, gen), torch.tensor([0.05]))
    data, _ = load_dataset(bundled_dataset_path(shadow.name), shadow)
    model = CVAE(shadow, latent_dim=2, condition_keys=["grasp_type", "grasp_size"], epochs=150,
                 standardize_condition=True).fit(data, seed=0, progress=False)
    policy = SynergyForcePolicy(model, None, "tripod", shadow.grasp_type_names, hand=shadow)
    tripod = data[(data["grasp_type"] == policy.grasp_type).all(-1)]["grasp_size"]
    assert torch.allclose(policy.conditions[[0, -1]], torch.stack([tripod.min(), tripod.max()]))  # its training range
    td = policy.reset(policy.sample_prior(3, gen), torch.full((3,), 0.05))
    lo, hi = policy.aperture_range(td).unbind(-1)
    assert bool((lo < hi).all())
    target = lo + torch.tensor([0.3, 0.5, 0.7], dtype=torch.float64) * (hi - lo)
    td.set(GRASP_SIZE, target)
    posture = policy(td).get(POSTURE)
    reached = HandKinematics(shadow).grasp_size(posture.double())
    assert bool(((reached - target).abs() < 0.05 * (hi - lo) + 1e-3).all())
    alone = policy(policy.reset(td.get(SYNERGY_Z)[1:2], torch.full((1,), 0.05)).set(GRASP_SIZE, target[1:2])).get(POSTURE)
    assert torch.allclose(alone[0], posture[1], atol=1e-5)  # a row does not depend on the others


def _fake_run(run_dir, rows, **config):
    """A finished force run dir: ``run.json`` with the composed config's protocol keys, ``results.json``."""
    import json

    base = {"controller": {"release_test": "tangential", "tangential": "sum", "gain": 2.0},
            "runner": {"candidates": 1, "latent": "prior"}, "robot": None,
            "props": {"objects": {"bottle": {"mass": 0.12}, "plastic_cup": {"mass": 0.008}, "chips_can": {"mass": 0.19}}}}
    for dotted, value in config.items():
        section, key = dotted.split("__")
        base[section][key] = value
    run_dir.mkdir(parents=True)
    (run_dir / "run.json").write_text(json.dumps({"status": "ok", "config": base, "overrides": ["runner.plots=false"]}))
    (run_dir / "results.json").write_text(json.dumps(rows))


def _row(experiment, prop, method, seed, success, held=float("nan"), admissible=True):
    row = {"experiment": experiment, "prop": prop, "method": method, "seed": seed, "valid": True, "success": float(success),
           "dropped": float(not success), "thrown": 0.0, "false_release": 0.0, "peak_normal_n": 2.0, "slip_mm": 5.0,
           "drop_mass_kg": float("nan") if math.isnan(held) else held, "final_mass_kg": 0.508, "physics_error": False}
    if not admissible:
        row.update(latent_admissible=False, grasp_failure="cannot open past the prop", drop_mass_kg=0.0, dropped=0.0)
    return row


def test_thesis_parts_judge_the_chapter_4_claims_from_fake_run_dirs(tmp_path):
    """From run dirs alone: the five experiments with exact intervals, paired feedback-vs-open-loop
    verdicts over seeds, a no-grasp sample counted as a failure, the mass growth, the G sweep and
    each variant's measured effect in the departures table; without runs, the commands that make them."""
    from tensorsyn.control.results import thesis_parts
    from tensorsyn.stats import HOLDS, REVERSED, UNRESOLVED

    empty = thesis_parts(tmp_path / "chapter4")
    assert len(empty) == 1 and "launchers/force.py" in "\n".join(empty[0].commands) and "fill" in empty[0].notes[0]
    assert all(d.effect == "not measured" for d in empty[0].departures if d.variant)

    seeds = range(5, 15)
    rows = [_row("pick_place", "bottle", "feedback", s, s != 5, admissible=s != 5) for s in seeds]  # seed 5: no grasp
    rows += [_row("pick_place", "bottle", "open_loop", s, False) for s in seeds]
    rows += [_row("coins", "plastic_cup", m, s, s % 2) for m in ("feedback", "open_loop") for s in seeds]
    rows += [_row("mass_growth", "plastic_cup", "feedback", s, True, held=0.45 + 0.005 * s) for s in seeds]
    rows += [_row("mass_growth", "plastic_cup", "open_loop", s, False, held=0.10 + 0.01 * (s % 3)) for s in seeds]
    _fake_run(tmp_path / "chapter4" / "default" / "five", rows)
    net = [_row("pick_place", "bottle", "feedback", s, False) for s in seeds[:5]]
    _fake_run(tmp_path / "chapter4" / "release_net", net, controller__release_test="net")
    weak = [_row("mass_growth", "plastic_cup", "feedback", s, False, held=0.05) for s in seeds[:5]]
    _fake_run(tmp_path / "chapter4" / "gain_0.5", weak, controller__gain=0.5)

    parts = thesis_parts(tmp_path / "chapter4")
    verdicts = {v.claim: v for p in parts for v in p.verdicts}
    pick = verdicts["feedback performs the simple pick and place (bottle), most episodes succeed"]
    assert pick.verdict == HOLDS and pick.n == 10 and "9/10" in pick.reason  # the no-grasp seed is counted, failed
    assert verdicts["feedback performs the cup handed over, coins added, handed back (plastic_cup), most episodes succeed"].verdict == UNRESOLVED
    paired = next(v for c, v in verdicts.items() if c.startswith("feedback succeeds more often than the open loop over the 2 experiments"))
    assert paired.verdict == HOLDS and "discordant 9 vs 0" in paired.reason
    mass = next(v for c, v in verdicts.items() if c.startswith("feedback holds more mass"))
    assert mass.verdict == HOLDS and mass.n == 10
    gain = next(v for c, v in verdicts.items() if c.startswith("G = 2 holds more of the growing mass than G = 0.5 "))
    assert gain.verdict == HOLDS and gain.n == 5
    tables = "\n".join(body for p in parts for _, body in p.tables)
    assert "| 9/10 [55, 100]% | 1 | 0 |" in tables   # Clopper-Pearson of 9/10; one no-grasp episode
    departures = {d.variant: d.effect for d in parts[0].departures}
    assert departures["controller.release_test=net"].startswith("feedback success 0/5 vs 4/5 (default)")
    assert departures["runner.candidates=256"] == "not measured"
    assert "G = 0.5: mass held 0.050 vs" in departures["controller.gain=0.5"]
    assert REVERSED not in {v.verdict for v in verdicts.values()}
