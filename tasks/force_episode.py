"""Run one force-control episode (controller or open loop) on a :class:`tasks.force.ForceTask` and score it.

Methods: ``feedback`` (grasp + release, thesis 4.2.3), ``no_release`` (the same controller without
the release logic) and ``open_loop`` (a fixed grasp size from the dataset, no force feedback: the
hand closes to it at a constant rate over the ``close`` phase and opens to g_max at the recorded
``open`` waypoint).

Scores (per episode): ``success`` (never dropped, and released onto the support or into the
person's hand), ``dropped``, ``slip_mm`` (largest displacement of the object in the hand frame
while carried, from the end of closing to the start of placing / handing over), ``peak_normal_n``
(largest mean normal force on the grasp's fingertips, noise-free), ``release_time_s`` (from the
RELEASE switch, or the open-loop opening, to the last hand-object contact) and
``post_release_speed`` (largest object speed in the 0.5 s after that: a thrown object is fast),
``drop_mass_kg`` (the object's mass when it first slipped more than ``drop_slip``: coins).
"""

from __future__ import annotations

import numpy as np
import torch
from dm_control import composer
from dm_control.rl.control import PhysicsError

from tasks.force import ForceTask, contact_grasp_size
from tensorsyn.control.grasp_size import RELEASE
from tensorsyn.control.keys import RELEASE_ENABLED, F_HIGH, F_LOW, F_NORMAL, F_TANGENTIAL, FINGERTIP_FORCE, FINGERTIP_ROTATION, GRASP_SIZE, GRASP_STATE, POSTURE
from tensorsyn.control.calibration import RecordedGrasp
from tensorsyn.control.policy import SynergyForcePolicy

METHODS = ("feedback", "no_release", "open_loop")
SIGNALS = ("time", "f_n", "f_t", "f_n_filtered", "f_t_filtered", "f_low", "f_high", "grasp_size", "state",
           "slip_mm", "contact", "object_z", "mass")


def _hand_contact(physics, task: ForceTask) -> bool:
    data, g = physics.data.ptr, task.scene.object_geom_id
    hand = task.scene.hand_geom_ids
    for i in range(data.ncon):
        c = data.contact[i]
        if (c.geom1 == g and c.geom2 in hand) or (c.geom2 == g and c.geom1 in hand):
            return True
    return False


LATENTS = ("prior", "dataset")


def _penetration(physics, task: ForceTask) -> float:
    """Deepest hand-prop penetration (m) in the current state."""
    data, g, hand = physics.data.ptr, task.scene.object_geom_id, task.scene.hand_geom_ids
    depth = 0.0
    for i in range(data.ncon):
        c = data.contact[i]
        if g in (c.geom1, c.geom2) and (c.geom1 in hand or c.geom2 in hand):
            depth = max(depth, -float(c.dist))
    return depth


def run_episode(env: composer.Environment, policy: SynergyForcePolicy, method: str, recorded: RecordedGrasp, *,
                seed: int, latent: str = "prior", open_margin: float = 0.01, squeeze_range: float = 0.05,
                released_force: float = 0.01, released_steps: int = 5, release_timeout: float = 3.0,
                drop_slip: float = 0.02, place_tolerance: float = 0.015,
                handover_tolerance: float = 0.03) -> tuple[dict[str, np.ndarray], dict[str, float]]:
    """One episode from the ``recorded`` grasp. The latent point is a prior sample (thesis) or the
    posterior mean of the recorded posture; with it, g_c is the grasp size whose decoded posture puts
    the fingertips where the recorded grasp measured them on the object. The hand opens at
    g_c + ``open_margin`` (= g_max), the controller may close to g_c - ``squeeze_range`` (= g_min),
    and the open-loop hand holds g_c minus the recorded squeeze (measured - commanded grasp size)."""
    if method not in METHODS:
        raise ValueError(f"method={method!r}: expected one of {METHODS}")
    if latent not in LATENTS:
        raise ValueError(f"latent={latent!r}: expected one of {LATENTS}")
    task: ForceTask = env.task
    hand, grasp_type = task.scene.hand, task.experiment.grasp_type
    gen = torch.Generator().manual_seed(seed)
    z = policy.encode(recorded.posture, recorded.grasp_size) if latent == "dataset" else None
    td = policy.reset(gen, 0.0, z)
    if policy.aperture:  # grasp sizes are fingertip apertures: the recorded ones carry over as measured
        lo, hi = policy.aperture_range
        g_contact, grasp_size = min(recorded.tip_distance, hi - open_margin), recorded.grasp_size
    else:
        sizes = torch.linspace(0.0, 0.15, 76)
        g_contact = contact_grasp_size(hand, policy.postures(td, sizes), sizes, recorded.tip_distance)
        grasp_size, lo = g_contact - (recorded.tip_distance - recorded.grasp_size), 0.0
    for _ in range(5):  # open further until the pre-grasp hand clears the prop
        g_open = g_contact + open_margin
        if policy.feedback:
            policy.controller.set_limits(max(lo, g_contact - squeeze_range), g_open)
        td = policy.reset(gen.manual_seed(seed), g_open, z)
        contact_posture, start_posture = policy.postures(td, policy.condition(torch.tensor([g_contact, g_open])))
        task.set_grasp(contact_posture, grasp_type, recorded.rotation.numpy(), start_posture)
        env.random_state.seed(seed)
        ts = env.reset()
        if _penetration(env.physics, task) < 0.002:
            break
        open_margin += 0.01
    physics, scene = env.physics, task.scene
    physics_error = None
    b = scene.object_body_id
    rows: dict[str, list] = {k: [] for k in SIGNALS}
    phases: list[str] = []
    ref = None
    slip = 0.0
    switch_t = open_t = last_contact_t = None
    quiet = 0
    released = False
    carried_phases = {"lift", "transport", "hold", "let_go"} | {p for p in task.trajectory.phases if p.startswith("coin_")}
    speeds_after: list[tuple[float, float]] = []
    drop_mass = None  # object mass (kg) when the slip first exceeded drop_slip (the coins experiment)
    while not task.done() and ts is not None and not ts.last():
        force = np.asarray(ts.observation["fingertip_force"], dtype=float)
        rot = np.asarray(ts.observation["fingertip_rotation"], dtype=float)
        state = physics.data.ptr
        if not (np.isfinite(state.qvel).all() and np.isfinite(state.efc_force[:state.nefc]).all()
                and np.abs(state.qvel).max() < 1e4):
            physics_error = f"{task.phase} at t={task.time:.2f}s: the simulation diverged"
            break  # a diverged simulation, not a sensor fault: score the episode as failed
        if method == "open_loop":
            opening = task.clock >= task.open_time()
            if opening and open_t is None:
                open_t = task.time
            closing = min(1.0, task.clock / task.experiment.durations["close"])  # the recorded closing motion
            target = g_open if opening else g_open + closing * (grasp_size - g_open)
            td.set(GRASP_SIZE, torch.tensor(target, dtype=torch.float64))
        else:
            # no release test while closing or lifting: at lift-off the pedestal still carries the prop,
            # which is exactly the release signature (support from below) of thesis 4.2.3
            td.set(RELEASE_ENABLED, torch.tensor(task.phase not in ("close", "lift", "let_go")))
            td.set(FINGERTIP_FORCE, torch.from_numpy(force).reshape(-1, 3))
            td.set(FINGERTIP_ROTATION, torch.from_numpy(rot).reshape(-1, 3, 3))
        td = policy(td)
        releasing = method == "feedback" and int(td.get(GRASP_STATE)) == RELEASE
        if releasing and switch_t is None:
            switch_t = task.time
        if releasing and not released:
            quiet = quiet + 1 if float(td.get(F_NORMAL)) < released_force else 0
            if quiet >= released_steps or task.time - switch_t > release_timeout:
                released = True
                task.retreat(physics)
            else:
                task.pause(True)
        ctrl = scene.posture_to_ctrl(td.get(POSTURE).numpy())[scene.actuator_ids]
        try:
            ts = env.step(ctrl)
        except PhysicsError as err:  # an unstable simulation scores as a failed episode, not a crash
            physics_error = f"{task.phase} at t={task.time:.2f}s: {err}"
            break

        data = physics.data.ptr
        true_force = task.sensors.exact(data)[0][task.grasp_tips]
        pos_in_hand = scene.object_pose_in_hand(data)[0]
        phase = task.phase
        if phase in carried_phases:
            ref = pos_in_hand if ref is None else ref
            slip = max(slip, float(np.linalg.norm(pos_in_hand - ref)))
            if slip > drop_slip and drop_mass is None:
                drop_mass = float(physics.model.body_mass[b])
        contact = _hand_contact(physics, task)
        if contact:
            last_contact_t = task.time
        elif last_contact_t is not None and (switch_t is not None or open_t is not None):
            speeds_after.append((task.time - last_contact_t, float(np.linalg.norm(data.qvel[scene.object_dof_adr[:3]]))))
        phases.append(phase)
        for key, value in (("time", task.time), ("f_n", true_force[:, 2].mean()),
                           ("f_t", np.linalg.norm(true_force[:, :2], axis=-1).mean()),
                           ("f_n_filtered", td.get(F_NORMAL, torch.tensor(np.nan))),
                           ("f_t_filtered", td.get(F_TANGENTIAL, torch.tensor(np.nan))),
                           ("f_low", td.get(F_LOW, torch.tensor(np.nan))), ("f_high", td.get(F_HIGH, torch.tensor(np.nan))),
                           ("grasp_size", td.get(GRASP_SIZE)), ("state", td.get(GRASP_STATE, torch.tensor(0))),
                           ("slip_mm", 1000 * slip), ("contact", contact), ("object_z", data.xpos[b, 2]),
                           ("mass", physics.model.body_mass[b])):
            rows[key].append(float(value))
    signals = {k: np.asarray(v) for k, v in rows.items()}
    signals["phase"] = np.asarray(phases)
    metrics = _score(task, physics, signals, slip, switch_t if method == "feedback" else open_t,
                     last_contact_t, speeds_after, drop_slip, place_tolerance, handover_tolerance)
    metrics.update(drop_mass_kg=float("nan") if drop_mass is None else drop_mass, g_contact=g_contact, g_open=g_open, g_fixed=grasp_size, physics_error=float(physics_error is not None))
    if physics_error is not None:
        metrics.update(success=0.0, dropped=1.0)
        print(f"physics error ({method}): {physics_error}")
    return signals, metrics


def _score(task, physics, signals, slip, release_start, last_contact_t, speeds_after, drop_slip,
           place_tolerance, handover_tolerance) -> dict[str, float]:
    data, scene = physics.data.ptr, task.scene
    pos = data.xpos[scene.object_body_id].copy()
    free = len(signals["contact"]) > 0 and not bool(signals["contact"][-1])
    dropped = slip > drop_slip
    if task.experiment.ending == "place":
        on_target = float(np.linalg.norm(pos - task.place_target)) < place_tolerance
    else:
        on_target = task.person.target is not None and float(np.linalg.norm(pos - task.person.target)) < handover_tolerance
    release_time = (last_contact_t - release_start) if (release_start is not None and last_contact_t is not None
                                                      and last_contact_t >= release_start and free) else float("nan")
    after = [v for t, v in speeds_after if t <= 0.5]
    return {
        "success": float(free and on_target and not dropped),
        "dropped": float(dropped),
        "released": float(free),
        "on_target": float(on_target),
        "slip_mm": 1000 * slip,
        "peak_normal_n": float(np.nanmax(signals["f_n"])) if len(signals["f_n"]) else float("nan"),
        "release_time_s": float(release_time),
        "post_release_speed": float(max(after)) if after else float("nan"),
        "final_mass_kg": float(physics.model.body_mass[scene.object_body_id]),
    }
