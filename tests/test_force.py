"""Fingertip force sensors in a held grasp, the wrist trajectory, the policy's posture guard, and a
one-minute smoke run of the force launcher."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from tasks.force import FingertipForceSensors, WristTrajectory
from tasks.force.sensors import _sensor_frame
from tensorsyn.sim.scene import build_grasp_scene
from tests.conftest import CONF

ROOT = Path(__file__).resolve().parents[1]


def test_sensor_frame_is_right_handed_with_z_into_the_pad():
    for normal in ([0, -1, 0], [-1, 0, 0], [0, -0.707, 0.707]):
        f = _sensor_frame(normal)
        assert np.allclose(f.T @ f, np.eye(3), atol=1e-9) and np.isclose(np.linalg.det(f), 1.0)
        assert np.allclose(f[:, 2], -np.asarray(normal) / np.linalg.norm(normal))


def test_sensors_in_a_held_pinch_match_mujocos_contact_wrenches(shadow, thesis_objects, grasp_physics):
    """The palmar pinch of conf/task/hold.yaml holds box_small: thumb and index press (f_z > 0), and
    the world-frame force on each distal segment is what MuJoCo's own ``cfrc_ext`` reports."""
    hold = OmegaConf.load(CONF / "task" / "hold.yaml").task
    obj = thesis_objects[hold.obj]
    scene = build_grasp_scene(shadow, obj, grasp_physics, "fixed")
    q = torch.zeros(shadow.n_joints, dtype=torch.float64)
    for name, angle in hold.posture.items():
        q[shadow.joint_index(name)] = angle
    q = shadow.apply_coupling(q).numpy()
    data = mujoco.MjData(scene.model)
    scene.set_state(data, q, hold.object_pos, hold.object_quat)
    for _ in range(300):
        mujoco.mj_step(scene.model, data)
    sensors = FingertipForceSensors(scene.model, shadow, ["th", "ff", "mf", "rf", "lf"], body_prefix="shadow/", noise_std=0.0)
    local, rot = sensors.read(data)
    assert local[0, 2] > 0.05 and local[1, 2] > 0.05  # thumb and index press the box
    assert np.allclose(np.einsum("tij,tj->ti", rot, local), sensors.world_forces(data), atol=1e-9)
    mujoco.mj_rnePostConstraint(scene.model, data)
    assert np.allclose(sensors.world_forces(data), data.cfrc_ext[sensors.body_ids, 3:], atol=1e-9)
    assert sensors.world_forces(data)[:, 2].sum() < 0  # the fingertips carry (part of) the weight
    noisy, _ = FingertipForceSensors(scene.model, shadow, ["th"], body_prefix="shadow/", noise_std=0.01).read(
        data, np.random.RandomState(0))
    assert not np.allclose(noisy[0], local[0])


def test_sensors_reject_a_missing_fingertip(shadow, grasp_physics):
    scene = build_grasp_scene(shadow, None, grasp_physics)
    with pytest.raises(ValueError, match="'thumb' is not in hand"):
        FingertipForceSensors(scene.model, shadow, ["thumb"], body_prefix="shadow/")


def test_wrist_trajectory_interpolates_and_names_phases():
    q0, q1 = np.array([1.0, 0, 0, 0]), np.array([np.cos(np.pi / 4), np.sin(np.pi / 4), 0, 0])
    traj = WristTrajectory().add(0.0, [0, 0, 0], q0, "close").add(1.0, [0, 0, 0], q0, "close").add(2.0, [0, 0, 1], q1, "lift")
    pos, quat, phase = traj.pose(2.0)
    assert phase == "lift" and np.allclose(pos, [0, 0, 0.5])
    assert np.isclose(2 * np.arccos(quat[0]), np.pi / 4)  # half of the 90 degree turn
    assert traj.phase_start("lift") == 1.0 and traj.pose(9.0)[2] == "lift"
    with pytest.raises(ValueError):
        traj.add(0.0, [0, 0, 0], q0, "bad")


def test_force_launcher_smoke(tmp_path):
    """launchers/force.py smoke=true: trains the cVAE, runs feedback + open loop on one prop."""
    out = tmp_path / "run"
    cmd = [sys.executable, str(ROOT / "launchers" / "force.py"), "smoke=true",
           f"hydra.run.dir={out}"]
    res = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=170,
                         env={"MUJOCO_GL": "osmesa", "PATH": "/usr/bin:/bin", "OMP_NUM_THREADS": "1", "PYTHONPATH": str(ROOT)})
    assert res.returncode == 0, res.stderr[-3000:]
    rows = json.loads((out / "results.json").read_text())
    assert [r["method"] for r in rows] == ["feedback", "open_loop"]
    for r in rows:
        assert {"experiment", "prop", "method", "seed", "valid", "success", "physics_error"} <= set(r)
        assert Path(r["plot"]).stat().st_size > 10_000
        assert np.isfinite(r["slip_mm"]) and np.isfinite(r["peak_normal_n"])
    assert (out / "results.md").read_text().startswith("| experiment |")
    record = json.loads((out / "run.json").read_text())
    assert record["seed"] == 0 and record["metrics"]["episodes"] == 2
    assert list((out / "force").rglob("*.csv"))


def test_weld_mount_moves_the_hand_with_real_velocity(shadow, grasp_physics):
    """The force task's wrist: a free hand welded to a mocap target follows it and, unlike a
    mocap-rooted hand (zero velocity in MuJoCo), moves with a velocity friction can act on."""
    scene = build_grasp_scene(shadow, None, grasp_physics, "weld", ((0.0, 0.0, 0.5), (1.0, 0.0, 0.0, 0.0)))
    data = mujoco.MjData(scene.model)
    for _ in range(250):
        data.mocap_pos[scene.mocap_id] = [0.0, 0.0, 0.5 + 0.02 * data.time]
        mujoco.mj_step(scene.model, data)
    assert abs(data.xpos[scene.mount_body_id][2] - data.mocap_pos[scene.mocap_id][2]) < 1e-3
    assert abs(data.cvel[scene.mount_body_id][5] - 0.02) < 2e-3
    mocap = build_grasp_scene(shadow, None, grasp_physics, "mocap", ((0.0, 0.0, 0.5), (1.0, 0.0, 0.0, 0.0)))
    data = mujoco.MjData(mocap.model)
    data.mocap_pos[mocap.mocap_id] = [0.0, 0.0, 0.51]
    mujoco.mj_step(mocap.model, data)
    assert np.allclose(data.cvel[mocap.mount_body_id], 0.0)  # why the force task does not use it


def test_jaco_arm_carries_the_hand_along_the_waypoints(shadow, grasp_physics, one_thread):
    """``robot=jaco``: the hand hangs at the Jaco's wrist (no free joint, no mocap) and the arm's
    operational space controller moves the wrist along a recorded 5 cm lift within its segment."""
    from dataclasses import replace

    from hydra import compose, initialize_config_dir
    from hydra.utils import instantiate

    from tensorsyn.control.calibration import recorded_grasp
    from tensorsyn.data import bundled_dataset_path, load_dataset
    from tests.conftest import load_conf

    with initialize_config_dir(str(CONF), version_base="1.3"):
        cfg = compose("force", overrides=["robot=jaco"])
    exp = instantiate(cfg.experiments.pick_place)
    exp = replace(exp, start=replace(exp.start, lift_height=0.05), durations={**exp.durations, "close": 0.2, "lift": 1.0})
    # the bottle: from the default base offset the Jaco reaches the cylinders' start wrist poses, not
    # the boxes' (README chapter 4)
    obj = load_conf("objects", "household")["bottle"]
    task = instantiate(cfg.task)(obj=obj, experiment=exp)
    assert task.scene.mount_qpos_adr.size == 0 and task.scene.mocap_id == -1
    td, manifest = load_dataset(bundled_dataset_path(shadow.name), shadow)
    rec = recorded_grasp(td, manifest, exp.grasp_type, obj)  # the runner's grasp: it fixes the wrist pose
    task.set_grasp(rec.posture, exp.grasp_type, rec.rotation.numpy(), rec.posture)
    env = task.environment(0)
    env.reset()
    data, mount = env.physics.data, task.scene.mount_body_id
    start = task.trajectory.pose(0.0)[0]
    assert np.linalg.norm(data.xpos[mount] - start) < 0.01  # the start pose by IK
    arm_q0 = np.asarray(data.qpos[task.wrist.robot._qpos_ids]).copy()
    ctrl = task.posture_to_ctrl(rec.posture.numpy())
    while task.clock < task.trajectory.phase_start("lift") + 1.0:
        env.step(ctrl)
    rise = float(data.xpos[mount][2] - start[2])
    assert rise > 0.025, f"the wrist rose {rise * 1000:.1f} mm of the commanded 50 mm"
    assert np.abs(np.asarray(data.qpos[task.wrist.robot._qpos_ids]) - arm_q0).max() > 0.02  # the arm's joints moved it
    assert task.tracking_error()["wrist_error_max_mm"] < 25.0


def test_the_jaco_base_is_the_first_candidate_from_which_the_arm_follows_the_waypoints(shadow, one_thread):
    """robot=jaco: each episode tries ``robot_base_offsets`` in turn and keeps the first from which the
    arm reaches the start pose and follows the waypoints (a base 3 m away reaches nothing); with none
    left, the reset is an UnreachablePose that names them. ``follows`` fails a path with a step faster
    than the joints' speed limits, or a pose out of reach."""
    from hydra import compose, initialize_config_dir
    from hydra.utils import instantiate

    from tensorsyn.control.calibration import recorded_grasp
    from tensorsyn.data import bundled_dataset_path, load_dataset
    from tensorsyn.sim.osc import UnreachablePose
    from tests.conftest import load_conf

    far, near = [-3.0, 0.0, 0.2], [-0.2, 0.4, 0.2]
    with initialize_config_dir(str(CONF), version_base="1.3"):
        cfg = compose("force", overrides=["robot=jaco", f"robot_base_offsets=[{far},{near}]"])
    exp = instantiate(cfg.experiments.pick_place)
    obj = load_conf("objects", "household")["bottle"]
    td, manifest = load_dataset(bundled_dataset_path(shadow.name), shadow)
    rec = recorded_grasp(td, manifest, exp.grasp_type, obj)
    task = instantiate(cfg.task)(obj=obj, experiment=exp)
    task.set_grasp(rec.posture, exp.grasp_type, rec.rotation.numpy(), rec.posture)
    env = task.environment(0)
    env.reset()
    start = task.trajectory.pose(0.0)[0]
    base = np.asarray(task.wrist.frame.pos)
    assert abs(base[2] - near[2]) < 1e-9 and 0.4 < np.linalg.norm(base[:2] - start[:2]) < 0.5  # the second candidate
    physics, robot = env.physics, task.wrist.robot
    palm, q0 = robot.palm_pose(physics), physics.data.qpos[robot.state_qpos].copy()

    def follows(shifts, **kw):  # from the start joints, the palm shifted (m, world) once every 50 ms
        physics.data.qpos[robot.state_qpos] = q0
        return robot.follows(physics, [(palm[0] + np.asarray(s), palm[1]) for s in shifts], 0.05, **kw)

    assert follows([[0.0, 0.0, 0.002 * k] for k in range(1, 6)])  # 4 cm/s
    assert not follows([[0.0, 0.0, 0.15]])                         # 15 cm in 50 ms
    assert not follows([[2.0, 0.0, 0.0]])                          # out of reach
    spike = [[0.0, 0.0, 0.0]] * 9 + [[0.0, 0.0, 0.03]]             # 3 cm in one step, still before it
    assert follows(spike) and not follows(spike, window=0.05)      # within the 0.5 s window's limit, over one step's

    with initialize_config_dir(str(CONF), version_base="1.3"):
        cfg = compose("force", overrides=["robot=jaco", f"robot_base_offsets=[{far}]"])
    task = instantiate(cfg.task)(obj=obj, experiment=exp)
    task.set_grasp(rec.posture, exp.grasp_type, rec.rotation.numpy(), rec.posture)
    with pytest.raises(UnreachablePose, match="robot_base_offsets"):
        task.environment(0).reset()


def test_pre_contact_movement_counts_until_the_first_hand_contact():
    """An episode is valid only if the prop stayed put until the hand first touched it: movement
    after that first contact is the method's, not the set-up's."""
    from tensorsyn.control.experiment import pre_contact_movement

    start = np.array([0.0, 0.0, 0.1])
    pos = np.array([[0.0, 0.0, 0.1], [0.0, 0.001, 0.1], [0.0, 0.003, 0.1], [0.0, 0.05, 0.1]])
    contact = np.array([False, False, True, True])
    assert pre_contact_movement(pos, start, contact) == pytest.approx(0.003)  # the push after contact is excluded
    fell = pos.copy()
    fell[1, 2] = 0.02  # fell off its support before any contact
    assert pre_contact_movement(fell, start, contact) == pytest.approx(0.08, abs=1e-4)
    assert pre_contact_movement(pos, start, np.zeros(4, dtype=bool)) == pytest.approx(0.05)  # never touched: all steps


def test_release_speed_is_the_fastest_object_speed_just_after_the_last_contact():
    from tensorsyn.control.experiment import release_speed

    time = np.arange(0.0, 2.0, 0.1)
    contact = time < 1.0
    speed = np.where(time < 1.0, 0.5, 0.02)  # carried fast, then put down gently
    speed[12] = 0.08
    speed[19] = 0.9  # long after: another event, not the release
    assert release_speed(time, contact, speed, release_start=0.5) == pytest.approx(0.08)
    speed[13] = 0.3  # thrown: fast within 0.5 s of the last contact
    assert release_speed(time, contact, speed, release_start=0.5) == pytest.approx(0.3)
    assert np.isnan(release_speed(time, contact, speed, release_start=None))  # never released
    assert np.isnan(release_speed(time, np.ones_like(contact), speed, release_start=0.5))  # still in contact


def test_coins_grow_the_mass_smoothly_without_divergence(shadow, one_thread):
    """The mass-growth experiment pours coin after coin into the cup held by the hand (the recorded grasp,
    after the person lets go): the mass grows by at most coin_mass x control step / pour per step,
    reaches cup + coins x coin_mass, and no step diverges (the old 70-90 g steps hit mjWARN_BADQACC)."""
    from dataclasses import replace

    from hydra import compose, initialize_config_dir
    from hydra.utils import instantiate

    from tensorsyn.control.calibration import recorded_grasp
    from tensorsyn.data import bundled_dataset_path, load_dataset

    with initialize_config_dir(str(CONF), version_base="1.3"):
        cfg = compose("force")
    exp = replace(instantiate(cfg.experiments.mass_growth), coins=4)
    obj = instantiate(cfg.props)["plastic_cup"]
    task = instantiate(cfg.task)(obj=obj, experiment=exp)
    td, manifest = load_dataset(bundled_dataset_path(shadow.name), shadow)
    rec = recorded_grasp(td, manifest, exp.grasp_type, obj)
    task.set_grasp(rec.posture, exp.grasp_type, rec.rotation.numpy(), rec.posture)
    env = task.environment(0)
    env.reset()
    ctrl = task.posture_to_ctrl(rec.posture.numpy())
    masses = []
    while task.phase != "hold":  # through the close, let-go and coin phases
        env.step(ctrl)
        assert not task.diverged(env.physics), f"diverged in {task.phase} at t={task.time:.2f}s"
        masses.append(task.measure(env.physics)["mass"])
    steps = np.diff(masses)
    assert steps.min() >= -1e-12 and steps.max() <= exp.coin_mass * 0.02 / exp.durations["pour"] + 1e-9
    assert masses[-1] == pytest.approx(obj.mass + 4 * exp.coin_mass)


def test_coins_update_the_constants_mujoco_derives_from_the_mass(shadow):
    """Adding coins sets what MuJoCo's mj_setConst would derive from the new mass (the inverse weights
    that scale contact softness, the mass matrix diagonal, the subtree masses): left at the empty
    cup's values, the 233 g cup crept out of its grip and the handover diverged."""
    import mujoco

    _, task, _ = _pick_place_task(shadow, "plastic_cup", "coins")
    model = task.scene.model
    task.payload.set(model, 0.233)
    fields = ("body_invweight0", "dof_invweight0", "dof_M0", "body_subtreemass")
    ours = {f: getattr(model, f).copy() for f in fields}
    mujoco.mj_setConst(model, mujoco.MjData(model))
    for f in fields:
        np.testing.assert_allclose(ours[f], getattr(model, f), rtol=1e-9, atol=1e-12, err_msg=f)


def _tripod_family(shadow, n: int = 41) -> torch.Tensor:
    """[n, n_joints] a tripod closing family: the dataset's first tripod posture scaled from 0.3x to 1.3x."""
    from tensorsyn.data import bundled_dataset_path, load_dataset, schema

    td, manifest = load_dataset(bundled_dataset_path(shadow.name), shadow)
    wanted = schema.one_hot(["tripod"], manifest["grasp_types"], "grasp types")
    posture = td.get(schema.POSTURE)[(td.get(schema.GRASP_TYPE) == wanted).all(-1)][0].double()
    from tensorsyn.hands.mjcf import joint_limits

    lim = joint_limits(shadow).double()
    scale = torch.linspace(0.3, 1.3, n, dtype=torch.float64)[:, None]
    return torch.minimum(torch.maximum(scale * posture, lim[:, 0]), lim[:, 1])


def test_admissible_families_open_beyond_and_close_below_the_prop(shadow):
    """A decoded family can grasp a prop only if its pads open past the prop's width + clearance
    and close below its width - squeeze: a family that never closes on the prop (the old dominant
    failure) or cannot open around it is rejected."""
    from tensorsyn.control.experiment import admissible, pad_gap

    family = _tripod_family(shadow)
    gap, facing = pad_gap(shadow, "tripod", family)
    lo, hi = float(gap.min()), float(gap.max())
    assert hi - lo > 0.02, "the test family must span a range of pad gaps"
    check = lambda width, **kw: bool(admissible(shadow, "tripod", family[None], width, kw.get("squeeze", 0.005),
                                                kw.get("clearance", 0.005), kw.get("min_facing", -1.0))[0])
    mid = (lo + hi) / 2
    assert check(mid)
    assert not check(lo + 0.003)       # the pads cannot squeeze 5 mm into it: contact without grip
    assert not check(hi - 0.003)       # the pads cannot open 5 mm past it: the hand starts inside it
    at_mid = int((gap - mid).abs().argmin())
    assert not check(mid, min_facing=float(facing[at_mid]) + 1e-3)  # pads not facing enough across the prop


class _KindsPolicy:
    """A fake policy whose i-th prior sample decodes the ``kinds[i]`` family ("open": never closes
    on the prop, "shut": starts inside it, "ok": ``family`` itself)."""

    grasp_type_name, feedback = "tripod", True

    def __init__(self, hand, family, kinds, width):
        from tensorsyn.control.experiment import pad_gap

        gap = pad_gap(hand, "tripod", family)[0]
        self.pick = {"open": family[gap >= width + 0.006], "shut": family[gap <= width - 0.006], "ok": family}
        self.kinds, self.conditions = kinds, torch.linspace(0.0, 1.0, len(family))

    def sample_prior(self, batch, generator):
        return torch.arange(batch, dtype=torch.float32)[:, None].repeat(1, 2)

    def postures(self, td, conditions):
        from tensorsyn.synergy.keys import SYNERGY_Z

        fams = [self.pick[self.kinds[int(z[0])]] for z in td.get(SYNERGY_Z)]
        return torch.stack([f[torch.linspace(0, len(f) - 1, conditions.shape[1]).long()] for f in fams])


def _latent_world(shadow, misaligned=()):
    """(family, prop width, a fake task on a box that wide, the recorded grasp) for the latent tests."""
    from types import SimpleNamespace

    from tensorsyn.control.experiment import pad_gap

    family = _tripod_family(shadow)
    gap = pad_gap(shadow, "tripod", family)[0]
    width = float((gap.min() + gap.max()) / 2)
    box = SimpleNamespace(name="box", sides=["x"], side_width=lambda side: width)
    task = SimpleNamespace(hand=shadow, obj=box, experiment=SimpleNamespace(squeeze=None), sensors=SimpleNamespace(n_tips=5),
                           grasp_tips=[0, 1, 2], tracking_error=dict,
                           squeeze_misalignment=lambda posture, *a: 30.0 if any(torch.equal(posture, p) for p in misaligned) else 0.0)
    return family, width, task, SimpleNamespace(rotation=torch.tensor([1.0, 0.0, 0.0, 0.0]))


def test_prior_latent_is_the_first_admissible_sample_and_rejections_are_counted(shadow):
    """``latent: prior`` with a search (``candidates`` > 1, the kept variant) draws seeded prior
    samples and keeps the first whose family can grasp the prop; the rejections are reported, and
    none admissible raises ``NoAdmissibleLatent`` naming the prop and the failed test."""
    from tensorsyn.control.experiment import ForceExperimentRunner, NoAdmissibleLatent

    misaligned = []  # postures whose squeeze the task reports as not opposed
    family, width, task, recorded = _latent_world(shadow, misaligned)
    runner = ForceExperimentRunner.__new__(ForceExperimentRunner)
    runner.latent, runner.candidates, runner.clearance, runner.squeeze, runner.min_facing = "prior", 4, 0.005, 0.005, 0.0
    runner.max_misalignment = 10.0
    z, rejected, fits = runner._latent(task, _KindsPolicy(shadow, family, ["open", "shut", "ok", "ok"], width), recorded, seed=0)
    assert rejected == 2 and float(z[0, 0]) == 2.0 and fits
    misaligned.extend(family)  # every posture of the admissible family squeezes sideways: none is kept
    with pytest.raises(NoAdmissibleLatent, match="max_misalignment"):
        runner._latent(task, _KindsPolicy(shadow, family, ["open", "shut", "ok", "ok"], width), recorded, seed=0)
    with pytest.raises(NoAdmissibleLatent, match="box"):
        runner._latent(task, _KindsPolicy(shadow, family, ["open", "shut", "open", "shut"], width), recorded, seed=0)


def test_one_prior_sample_by_default_and_one_that_cannot_grasp_is_a_failed_row(shadow, monkeypatch):
    """The shipped runner decodes one prior sample per episode (thesis 4.2.3: ``candidates: 1``). A
    sample whose pads cannot open past the prop fails the episode: a valid row with success 0,
    counted in the method's rate, not an invalid (excluded) one. A sample that opens around the
    prop but fails the admissibility test (it never closes on it) is run as it is, marked
    ``latent_admissible: false``, and an admissible one is used as is."""
    from types import SimpleNamespace

    import tensorsyn.control.experiment as ex

    family, width, task, recorded = _latent_world(shadow)
    shipped = OmegaConf.load(Path(__file__).resolve().parents[1] / "conf" / "force.yaml").runner
    assert shipped.candidates == 1
    kw = {k: v for k, v in OmegaConf.to_container(shipped).items() if k not in ("_target_", "task", "policy", "controller")}
    kinds = {}
    runner = ex.ForceExperimentRunner(task=lambda obj, experiment: task, controller=lambda **k: None,
                                      policy=lambda **k: _KindsPolicy(shadow, family, kinds["now"], width),
                                      **{**kw, "methods": ["feedback"], "strategies": _shipped_methods(), "seeds": [0], "plots": False})
    monkeypatch.setattr(ex, "recorded_grasp", lambda *args: recorded)
    exp = SimpleNamespace(name="pick_place", props=["box"], grasp_type="tripod")
    exp.for_prop = lambda prop: exp
    kinds["now"] = ["shut", "ok"]  # the one sample starts inside the box; the second (not drawn) could grasp it
    rows = runner.run(None, {"pick_place": exp}, {"box": task.obj}, None, {"grasp_types": ["tripod"]})
    assert [(r["valid"], r["success"], r["latent_admissible"], r["dropped"]) for r in rows] == [(True, 0.0, False, 0.0)]
    assert "runner.candidates=1" in rows[0]["grasp_failure"]
    summary = runner.summary(rows)
    assert summary["invalid"] == 0 and summary["no_grasp"] == 1
    assert summary["feedback/valid_episodes"] == 1 and summary["feedback/success_rate"] == 0.0
    for kind, fits in (("open", False), ("ok", True)):
        z, rejected, admissible = runner._latent(task, _KindsPolicy(shadow, family, [kind], width), recorded, seed=0)
        assert (rejected, float(z[0, 0]), admissible) == (0, 0.0, fits), kind


def _shipped_methods() -> dict:
    """conf/force_method/*.yaml built, by name (what the composed ``runner.strategies`` holds)."""
    from hydra.utils import instantiate

    return {p.stem: instantiate(OmegaConf.load(p)) for p in sorted((CONF / "force_method").glob("*.yaml"))}


def test_the_methods_are_strategies_chosen_by_name():
    """Each method of ``runner.methods`` is the ``_target_`` of that name in ``runner.strategies``
    (conf/force_method/): the feedback methods build the controller (with or without release) and
    feed it the fingertip forces; the open loops build none and command the grasp size, closing
    from g_open to their fixed size over ``close`` and opening to g_max at the ``open`` waypoint,
    the tight one at g_min. A new method is a YAML: composed under a new name, the runner takes it."""
    from types import SimpleNamespace

    from hydra import compose, initialize_config_dir
    from hydra.errors import InstantiationException
    from hydra.utils import instantiate
    from tensordict import TensorDict

    from tensorsyn.control.keys import FINGERTIP_FORCE, GRASP_SIZE, RELEASE_ENABLED

    methods = _shipped_methods()
    assert sorted(methods) == ["feedback", "no_release", "open_loop", "open_loop_tight"]
    made = {name: m.controller(lambda **kw: kw, 5, [0, 1, 2]) for name, m in methods.items()}
    assert made["feedback"]["release"] is True and made["no_release"]["release"] is False
    assert made["open_loop"] is None and made["open_loop_tight"] is None
    assert [methods[n].fixed_grasp_size(0.03, 0.01) for n in ("feedback", "open_loop", "open_loop_tight")] == [0.03, 0.03, 0.01]

    world = SimpleNamespace(phase="close", clock=2.5, open_time=lambda: 4.0, experiment=SimpleNamespace(durations={"close": 5.0}))
    sizes = {"g_open": 0.05, "g_fixed": 0.03, "g_max": 0.07}
    obs = {"fingertip_force": np.ones((5, 3)), "fingertip_rotation": np.tile(np.eye(3), (5, 1, 1))}
    td = TensorDict({}, [1])
    assert methods["feedback"].inputs(td, world, obs, sizes) is False
    assert not bool(td.get(RELEASE_ENABLED)[0]) and td.get(FINGERTIP_FORCE).shape == (1, 5, 3) and GRASP_SIZE not in td.keys()
    world.phase = "transport"
    methods["no_release"].inputs(td, world, obs, sizes)
    assert bool(td.get(RELEASE_ENABLED)[0])
    assert methods["open_loop"].inputs(td, world, obs, sizes) is False  # half-way through close: half-way closed
    assert float(td.get(GRASP_SIZE)[0]) == pytest.approx(0.04)
    world.clock = 4.0
    assert methods["open_loop"].inputs(td, world, obs, sizes) is True and float(td.get(GRASP_SIZE)[0]) == 0.07

    with initialize_config_dir(str(CONF), version_base="1.3"):
        cfg = compose("force", overrides=["+force_method@runner.strategies.loose=open_loop", "runner.methods=[loose]"])
    runner = instantiate(cfg.runner, task=None, policy=None, controller=None)
    assert list(runner.strategies) == ["loose"] and type(runner.strategies["loose"]).__name__ == "OpenLoop"
    with pytest.raises(InstantiationException, match="'closed_loop'.* not in runner.strategies"):
        instantiate(cfg.runner, task=None, policy=None, controller=None, methods=["closed_loop"])


def _pick_place_task(shadow, prop: str, experiment: str = "pick_place"):
    """A shipped experiment (pick and place by default), its ForceTask on ``prop`` and the prop's recorded grasp."""
    from hydra import compose, initialize_config_dir
    from hydra.utils import instantiate

    from tensorsyn.control.calibration import recorded_grasp
    from tensorsyn.data import bundled_dataset_path, load_dataset

    with initialize_config_dir(str(CONF), version_base="1.3"):
        cfg = compose("force")
    exp = instantiate(cfg.experiments[experiment])
    obj = instantiate(cfg.props)[prop]
    task = instantiate(cfg.task)(obj=obj, experiment=exp)
    td, manifest = load_dataset(bundled_dataset_path(shadow.name), shadow)
    return exp, task, recorded_grasp(td, manifest, exp.grasp_type, obj)


def test_a_cylinder_is_seated_where_the_grasp_fingers_reach_it_together(shadow):
    """The chips can is seated where the tripod's three distal capsules are equally far from its
    side (centred between the pad points they were 0-4 mm apart: the middle finger met it first);
    moving it off that seat makes them unequal again, and the misalignment of the squeeze is the
    angle between the thumb's and the fingers' contact normals on it."""
    from tasks.force.seating import capsule_segments, placement, surface

    exp, task, rec = _pick_place_task(shadow, "chips_can")
    posture = rec.posture.double()
    segments = capsule_segments(task._kinematics, task._capsules, posture)
    centre, rot, _ = placement(task.hand, task.obj, segments, posture, exp.grasp_type, rec.rotation.numpy())
    clearance, normal = surface(task.obj, segments, centre, rot)
    assert np.ptp(clearance) < 2e-4
    across = np.cross(rot[:, 2], normal[0])  # sideways, across the opposition, in the can's cross-section
    moved = surface(task.obj, segments, centre + 0.004 * across, rot)[0]
    assert np.ptp(moved) > 2e-3
    side = np.array([c[1] for c in task._capsules])
    thumb, fingers = normal[side < 0].mean(0), normal[side > 0].mean(0)
    expected = np.degrees(np.arccos(-(thumb @ fingers) / np.linalg.norm(thumb) / np.linalg.norm(fingers)))
    assert task.squeeze_misalignment(posture, exp.grasp_type, rec.rotation.numpy()) == pytest.approx(expected)
    _, box_task, box_rec = _pick_place_task(shadow, "juice_box")
    assert box_task.squeeze_misalignment(box_rec.posture.double(), exp.grasp_type, box_rec.rotation.numpy()) == 0.0


@pytest.mark.parametrize("prop", ["juice_box", "foam_brick", "chips_can"])
def test_the_prop_rests_where_the_grasp_fingertips_are_above_its_base(shadow, prop):
    """The supports collide with the prop only, so a resting pose whose grasp axis stands vertical
    put the boxes' index and middle 1.3-2.4 cm inside the support, under the box: the retreat after
    the release lifted it off again. At the start of the episode, every distal capsule of the grasp
    fingertips (as MuJoCo places it) lies above the prop's base."""
    import mujoco

    from tasks.force.seating import lowest_point

    exp, task, rec = _pick_place_task(shadow, prop)
    task.set_grasp(rec.posture, exp.grasp_type, rec.rotation.numpy(), rec.posture)
    env = task.environment(0)
    env.reset()
    model, data = env.physics.model.ptr, env.physics.data.ptr
    b = task.scene.object_body_id
    base = data.xpos[b][2] - lowest_point(task.obj, data.xmat[b].reshape(3, 3))
    bodies = {int(task.sensors.body_ids[i]) for i in task.grasp_tips}
    lowest = [data.geom_xpos[g][2] - abs(data.geom_xmat[g][8]) * model.geom_size[g][1] - model.geom_size[g][0]
              for g in range(model.ngeom) if model.geom_bodyid[g] in bodies and model.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE]
    assert len(lowest) >= len(task.grasp_tips) and min(lowest) > base


def test_the_turn_about_the_grasp_axis_keeps_the_wrist_above_the_place_support(shadow):
    """rotate_place turns the chips can 90 degrees about the grasp axis in the sense that leaves the
    wrist highest: the other sense put the Shadow mount 3.5 cm above the table at the hold and the
    place descent drove it into the floor (the tilted hand lifted the can instead of setting it down)."""
    from tensorsyn.rotations import quat_to_matrix

    exp, task, rec = _pick_place_task(shadow, "chips_can", "rotate_place")
    task.set_grasp(rec.posture, exp.grasp_type, rec.rotation.numpy(), rec.posture)
    task._plan()
    traj = task.trajectory
    start, hold = (traj.pose(traj.phase_start(p))[:2] for p in ("close", "place"))
    turn = quat_to_matrix(hold[1]) @ quat_to_matrix(start[1]).T
    assert np.degrees(np.arccos(np.clip((np.trace(turn) - 1) / 2, -1, 1))) == pytest.approx(exp.rotation_deg, abs=1e-6)
    lowest = min(traj.pose(t)[0][2] for t in np.linspace(0.0, traj.duration, 400))
    assert lowest > exp.ending.support_height


def _experiment(**fields):
    """A ForceExperiment in code: the shared values of conf/force_experiment/base.yaml with ``fields``."""
    from tasks.force import ForceExperiment

    base = OmegaConf.to_container(OmegaConf.load(CONF / "force_experiment" / "base.yaml"))
    return ForceExperiment(**{**{k: v for k, v in base.items() if k != "_target_"}, **fields})


def test_an_experiment_needs_every_phase_duration_and_no_other():
    """The durations table is the YAML's in full (no table in code): a phase left out or misspelt is named."""
    from tasks.force.modes import PlaceEnding, TableStart

    base = OmegaConf.to_container(OmegaConf.load(CONF / "force_experiment" / "base.yaml"))["durations"]
    parts = dict(name="x", props=["bottle"], start=TableStart(0.08, 0.08), ending=PlaceEnding(0.08, 0.015))
    assert _experiment(**parts).durations == base
    with pytest.raises(ValueError, match=r"\[\] are not phases, \['pour'\] are missing"):
        _experiment(**parts, durations={k: v for k, v in base.items() if k != "pour"})
    with pytest.raises(ValueError, match=r"\['transprot'\] are not phases"):
        _experiment(**parts, durations={**base, "transprot": 3.0})


def test_an_experiment_runs_a_prop_with_its_own_grasp_type():
    """pick_place grasps the spheres with the lateral tripod (no tripod family opens past the 6 cm
    balls or squeezes the 4.5 cm one opposed) and every other prop with the tripod; naming a prop the
    experiment does not have is an error that names it."""
    from hydra import compose, initialize_config_dir
    from hydra.utils import instantiate

    from tasks.force.modes import PlaceEnding, TableStart

    with initialize_config_dir(str(CONF), version_base="1.3"):
        exp = instantiate(compose("force").experiments.pick_place)
    assert {p: exp.for_prop(p).grasp_type for p in ("tennis_ball", "apple", "paper_ball", "bottle")} == {
        "tennis_ball": "lateral_tripod", "apple": "lateral_tripod", "paper_ball": "lateral_tripod", "bottle": "tripod"}
    assert exp.for_prop("bottle").durations == exp.durations
    with pytest.raises(ValueError, match="'mug'"):
        _experiment(name="x", props=["bottle"], start=TableStart(0.08, 0.08), ending=PlaceEnding(0.08, 0.015),
                    prop_grasp_types={"mug": "tripod"})


def test_start_and_ending_are_parts_chosen_by_target(shadow):
    """Where the prop starts and where it goes are parts (conf/force_experiment/start/, ending/):
    pick_place picks from the pick support and sets down on the place support; coins is handed over
    in the air, held by the person until the hand has closed, and handed back, with no support; each
    part plans its own waypoints. Coins poured into a prop on the table are refused by its start."""
    from tasks.force.modes import HandoverEnding, PersonStart, PlaceEnding, TableStart

    plans = {}
    for name, prop in (("pick_place", "bottle"), ("coins", "plastic_cup")):
        exp, task, rec = _pick_place_task(shadow, prop, name)
        task.set_grasp(rec.posture, exp.grasp_type, rec.rotation.numpy(), rec.posture)
        env = task.environment(0)
        env.reset()
        supports = [g.name for g in task.root_entity.mjcf_model.find_all("geom") if g.name and g.name.endswith("_support")]
        plans[name] = (type(exp.start), type(exp.ending), sorted(supports), list(dict.fromkeys(task.trajectory.phases)),
                       task.person.engaged, task.place_target is None)
    assert plans["pick_place"] == (TableStart, PlaceEnding, ["pick_support", "place_support"],
                                   ["close", "lift", "transport", "hold", "place", "open", "retreat"], False, False)
    assert plans["coins"] == (PersonStart, HandoverEnding, [],
                              ["close", "let_go", "coin_1", "coin_2", "coin_3", "hold", "handover", "open", "retreat"], True, True)
    with pytest.raises(ValueError, match="PersonStart"):
        _experiment(name="x", props=["bottle"], start=TableStart(0.08, 0.08), ending=HandoverEnding(), coins=1)


def test_a_place_is_judged_where_the_hand_lets_go_and_the_prop_must_still_rest_on_the_support(shadow):
    """A can let go on the target that then rolls 2 cm along the support is placed; one let go 2 cm
    off the target, or one that ends below the support's height (rolled off), is not."""
    _, task, _ = _pick_place_task(shadow, "chips_can")
    task.place_target = target = np.array([0.0, 0.15, 0.14])
    rolled = target + [0.02, 0.0, 0.0]
    assert task.on_target(target + 0.003, rolled, 0.015, 0.03)
    assert not task.on_target(target + [0.02, 0.0, 0.0], rolled, 0.015, 0.03)
    assert not task.on_target(target, target - [0.0, 0.0, 0.05], 0.015, 0.03)


def test_episode_starts_pre_shaped_and_the_light_cup_stays_put_until_touched(shadow, one_thread):
    """The hand's joints start at the open pre-grasp posture (not the flat hand sweeping onto it):
    holding that posture, the 8 g cup on its support does not move in 0.5 s."""
    exp, task, rec = _pick_place_task(shadow, "plastic_cup")
    family = _tripod_family(shadow)
    start = family[0]  # far more open than the contact posture
    task.set_grasp(rec.posture, exp.grasp_type, rec.rotation.numpy(), start)
    env = task.environment(0)
    env.reset()
    np.testing.assert_allclose(env.physics.data.qpos[task.scene.hand_qpos_adr], start.numpy())
    p0 = task.measure(env.physics)["object_pos"]
    ctrl = task.posture_to_ctrl(start.numpy())
    for _ in range(25):
        env.step(ctrl)
    m = task.measure(env.physics)
    assert not m["contact"] and np.linalg.norm(m["object_pos"] - p0) < 1e-3


def test_wrist_trajectory_moves_the_tool_point_on_a_straight_line_while_turning():
    """With a tool point (the grasp centre, 35 cm ahead of the wrist) the turn happens about it: it
    stays on the straight line between waypoints (interpolating the wrist swung it 10 cm off)."""
    from tensorsyn.rotations import axis_angle_quat, quat_rotate

    tool = np.array([0.0, 0.0, 0.35])
    q0, q1 = np.array([1.0, 0, 0, 0]), np.asarray(axis_angle_quat(np.array([1.0, 0, 0]), np.pi / 2))
    start, end = np.array([0.0, 0.0, 0.2]), np.array([0.0, 0.15, 0.2])   # tool positions
    traj = WristTrajectory(tool=tool).add(0.0, start - quat_rotate(q0, tool), q0, "hold")
    traj.add(1.5, end - quat_rotate(q1, tool), q1, "transport")
    for t in np.linspace(0.0, 1.5, 7):
        pos, quat, _ = traj.pose(t)
        np.testing.assert_allclose(pos + quat_rotate(quat, tool), start + (end - start) * t / 1.5, atol=1e-9)
    plain = WristTrajectory().add(0.0, start - quat_rotate(q0, tool), q0, "hold").add(1.5, end - quat_rotate(q1, tool), q1, "transport")
    pos, quat, _ = plain.pose(0.75)
    assert np.linalg.norm(pos + quat_rotate(quat, tool) - (start + end) / 2) > 0.09


def test_release_backs_off_along_the_props_push_then_retreats_straight_up(shadow, one_thread):
    """Once the prop is let go the wrist backs off ``backoff`` along the net force the prop still
    pushes the fingertips with (above ``backoff_force``), then rises ``retreat_height``; a weaker
    push has no reliable direction: straight up (hand-written sensor forces)."""
    exp, task, rec = _pick_place_task(shadow, "bottle")
    task.set_grasp(rec.posture, exp.grasp_type, rec.rotation.numpy(), rec.posture)
    env = task.environment(0)
    d = exp.durations
    for push, backs_off in (([0.3, -0.4, 0.0], True), ([0.02, 0.0, 0.01], False)):
        env.reset()
        start = env.physics.data.mocap_pos[task.scene.mocap_id].copy()
        forces = np.zeros((task.sensors.n_tips, 3))
        forces[0], forces[1] = np.asarray(push) / 2, np.asarray(push) / 2   # two tips; their sum is the push
        task.sensors.world_forces = lambda data, f=forces: f
        task.retreat(env.physics)
        up = np.array([0.0, 0.0, exp.retreat_height])
        if backs_off:
            away = start + exp.backoff * np.asarray(push) / np.linalg.norm(push)
            np.testing.assert_allclose(task.trajectory.pose(d["backoff"])[0], away, atol=1e-9)
            np.testing.assert_allclose(task.trajectory.pose(d["backoff"] + d["retreat"])[0], away + up, atol=1e-9)
        else:
            np.testing.assert_allclose(task.trajectory.pose(d["retreat"])[0], start + up, atol=1e-9)
        assert task.phase == "retreat" and not task.done()


def test_an_unreachable_start_pose_is_an_invalid_row_not_a_crash(monkeypatch):
    """The arm that cannot reach an episode's start pose (``UnreachablePose``, e.g. the Jaco's IK)
    fails that episode's set-up: a ``valid: false`` row with the reason, and the run goes on."""
    from types import SimpleNamespace

    import tensorsyn.control.experiment as ex
    from tensorsyn.sim.osc import UnreachablePose

    task = SimpleNamespace(sensors=SimpleNamespace(n_tips=5), grasp_tips=[0, 1, 2], hand=None)
    runner = ex.ForceExperimentRunner(
        task=lambda obj, experiment: task, policy=lambda **kw: None, controller=lambda **kw: None, methods=["feedback"],
        strategies=_shipped_methods(), seeds=[0, 1], latent="prior", candidates=1, clearance=0.008, squeeze=0.005, min_facing=0.5, max_misalignment=10.0,
        squeeze_range=0.05,
        released_force=0.01, released_steps=5, release_timeout=3.0, max_release_speed=0.1, drop_slip=0.02,
        place_tolerance=0.015, handover_tolerance=0.03, pre_contact_tolerance=0.005, touch_force=0.05, plots=False)
    monkeypatch.setattr(ex, "recorded_grasp", lambda *args: None)

    def unreachable(*args):
        raise UnreachablePose("jaco: no start pose for the palm")

    monkeypatch.setattr(runner, "episode", unreachable)
    exp = SimpleNamespace(name="pick_place", props=["bottle"], grasp_type="tripod")
    exp.for_prop = lambda prop: exp
    rows = runner.run(None, {"pick_place": exp}, {"bottle": SimpleNamespace(name="bottle")}, None, {"grasp_types": ["tripod"]})
    assert [(r["seed"], r["valid"], r["success"], r["physics_error"]) for r in rows] == [(0, False, 0.0, False), (1, False, 0.0, False)]
    assert "no start pose" in rows[0]["invalid_reason"]
    assert runner.summary(rows)["invalid"] == 2


def test_the_runner_reads_only_what_the_force_world_protocol_declares(shadow):
    """``ForceExperimentRunner`` depends on :class:`tensorsyn.control.world.ForceWorld`, not on
    ``ForceTask``: every ``task.<member>`` it reads is declared there, and the shipped task has them all."""
    import ast
    import inspect

    import tensorsyn.control.experiment as ex
    from tensorsyn.control.world import ForceWorld

    import tensorsyn.control.methods as methods

    declared = {n for n in [*vars(ForceWorld), *ForceWorld.__annotations__] if not n.startswith("_")}
    used = {node.attr for module, name in ((ex, "task"), (methods, "world")) for node in ast.walk(ast.parse(inspect.getsource(module)))
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == name}
    assert used and used <= declared, sorted(used - declared)
    _, task, _ = _pick_place_task(shadow, "juice_box")  # before set_grasp: no trajectory, its properties cannot be read
    assert [n for n in declared if not (hasattr(type(task), n) or n in vars(task))] == []
    assert task.tracking_error() == {}  # the welded wrist follows its waypoints exactly: no extra metrics


def test_the_robot_group_picks_the_wrist_strategy():
    """``robot`` unset welds the free wrist; ``robot=jaco`` carries the hand at the arm's wrist (conf/force.yaml task.wrist)."""
    from hydra import compose, initialize_config_dir
    from hydra.utils import instantiate

    from tasks.force import ArmWrist, WeldedWrist

    with initialize_config_dir(config_dir=str(Path(__file__).resolve().parents[1] / "conf"), version_base=None):
        welded, arm = (instantiate(compose("force", overrides=o).task.wrist)() for o in ([], ["robot=jaco"]))
    assert type(welded) is WeldedWrist and welded.mount == "weld" and welded.tracking_error() == {}
    assert type(arm) is ArmWrist and arm.mount == "fixed" and arm.robot is None  # attached to the task's arena later
    with pytest.raises(ValueError, match="robot_base_offsets"):
        ArmWrist(robot=lambda arena, hand: None, base_offsets=[[0.1, 0.2]])
