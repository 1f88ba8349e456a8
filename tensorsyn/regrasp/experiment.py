"""The regrasp experiment (thesis 3.2.3): every trajectory variant x ordered grasp pair x run.

Runs of the same (start grasp, run index) share one perturbation and one settled state, and runs of
the same (pair, run) share the actuator noise, whatever the model: the models are compared on
common random numbers, and the settle phase is simulated once per start grasp and run.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from tqdm.auto import tqdm

from tensorsyn.data import schema
from tensorsyn.regrasp.execute import RegraspExecutor
from tensorsyn.regrasp.grasps import grasp_type_names, thumb_opposed
from tensorsyn.regrasp.protocol import HoldOutcome, StartPerturbation, actuator_noise, control_schedule, run_seed, targets
from tensorsyn.runs import NoResult
from tensorsyn.synergy import RegraspTrajectory, SynergyModel
from tensorsyn.synergy.keys import TRAJECTORY

# Seed streams (first key of run_seed).
_START, _NOISE = 0, 1


def start_posture(grasps: TensorDictBase) -> torch.Tensor:
    """Joint angles a start grasp is placed at: the dataset's contact posture (fingers in contact
    at the end of its verification) where there is one, else the measured, else the commanded posture."""
    key = next(k for k in (schema.CONTACT_POSTURE, schema.MEASURED_POSTURE, schema.POSTURE) if k in grasps.keys())
    return grasps[key]


def trajectories(variants: Mapping[str, tuple[SynergyModel | None, Mapping[str, float]]], grasps: TensorDictBase,
                 pairs: np.ndarray, steps: int, anchor: str = "none") -> dict[str, np.ndarray]:
    """[P, steps, n_joints] trajectory per variant: name -> (model or None for joint interpolation,
    condition offset applied while decoding); ``anchor`` as in :class:`RegraspTrajectory`."""
    pair_td = TensorDict({"start": grasps[torch.as_tensor(pairs[:, 0])], "goal": grasps[torch.as_tensor(pairs[:, 1])]},
                         batch_size=[len(pairs)])
    out = {}
    for name, (model, offset) in variants.items():
        module = RegraspTrajectory(model, steps=steps, condition_offset=offset or None, anchor=anchor)
        out[name] = module(pair_td.clone(False))[TRAJECTORY].double().numpy()
    return out


def schedule(executor: RegraspExecutor, start_ctrl: np.ndarray, trajectory: np.ndarray, noise_seed: int) -> np.ndarray:
    """[nstep, nu] actuator targets of one execution: ramps through the noisy waypoints, then the hold."""
    cfg, scene = executor.cfg, executor.scene
    noise = actuator_noise(noise_seed, cfg, len(trajectory), scene.model.nu)
    return control_schedule(start_ctrl, targets(scene, trajectory, noise), cfg.steps_per_waypoint,
                            cfg.steps(cfg.hold_time, executor.dt))


def replay(executor: RegraspExecutor, grasps: TensorDictBase, start: int, trajectory: np.ndarray,
           start_seed: int, noise_seed: int) -> tuple[HoldOutcome, HoldOutcome | None]:
    """One execution from its recorded seeds: (settle outcome, final outcome or None if excluded)."""
    g = grasps[start]
    pert = StartPerturbation.sample(start_seed, executor.cfg)
    world = executor.world(pert)
    command = g[schema.POSTURE].double().numpy()
    settled = executor.settle([world], [pert], start_posture(g).double().numpy()[None], command[None],
                              g[schema.POSITION].double().numpy()[None], g[schema.ROTATION].double().numpy()[None],
                              [grasp_type_names(grasps, executor.scene.hand.grasp_type_names)[start]])
    if not settled.held[0]:
        return settled.outcome[0], None
    control = schedule(executor, targets(executor.scene, command), np.asarray(trajectory, dtype=float), noise_seed)
    return settled.outcome[0], executor.execute([world], settled.state, settled.pos, settled.quat, control[None])[0]


def run_experiment(executor: RegraspExecutor, grasps: TensorDictBase, pairs: np.ndarray,
                   trajectories: Mapping[str, np.ndarray], runs: int, seed: int,
                   progress: bool = True) -> dict[str, np.ndarray]:
    """Execute every trajectory ``runs`` times; flat result arrays, one row per execution
    (``variant`` indexes ``list(trajectories)``), plus ``settle_*`` arrays per start grasp x run and
    the trajectories themselves."""
    cfg, scene, names = executor.cfg, executor.scene, list(trajectories)
    types = grasp_type_names(grasps, scene.hand.grasp_type_names)
    q0 = start_posture(grasps).double().numpy()
    command = grasps[schema.POSTURE].double().numpy()
    pos, quat = grasps[schema.POSITION].double().numpy(), grasps[schema.ROTATION].double().numpy()
    rows = {k: [] for k in ("variant", "pair", "start", "goal", "run", "start_seed", "noise_seed", "excluded",
                            "success", "contacts_ok", "drift", "rotation")}
    settle = {k: [] for k in ("start", "run", "seed", "friction_scale", "held", "contacts_ok", "drift", "rotation")}
    bar = tqdm(total=len(names) * len(pairs) * runs, desc="regrasp executions", disable=not progress)
    for g in np.unique(pairs[:, 0]):
        perts = [StartPerturbation.sample(run_seed(seed, _START, g, r), cfg) for r in range(runs)]
        worlds = [executor.world(p) for p in perts]
        settled = executor.settle(worlds, perts, q0[[g] * runs], command[[g] * runs], pos[[g] * runs],
                                  quat[[g] * runs], [types[g]] * runs)
        for r, (p, o) in enumerate(zip(perts, settled.outcome)):
            for k, v in zip(settle, (g, r, p.seed, p.friction_scale, o.success, o.contacts_ok, o.drift, o.rotation)):
                settle[k].append(v)
        jobs = [(v, p, r) for p in np.flatnonzero(pairs[:, 0] == g) for v in range(len(names)) for r in range(runs)]
        start_ctrl = targets(scene, command[g])
        noise_seed = {(p, r): run_seed(seed, _NOISE, *pairs[p], r) for _, p, r in jobs}
        run_jobs = [j for j in jobs if settled.held[j[2]]]
        outcomes = []
        for c in range(0, len(run_jobs), executor.chunk):
            chunk = run_jobs[c:c + executor.chunk]
            control = np.stack([schedule(executor, start_ctrl, trajectories[names[v]][p], noise_seed[p, r])
                                for v, p, r in chunk])
            rs = [r for _, _, r in chunk]
            outcomes += executor.execute([worlds[r] for r in rs], settled.state[rs], settled.pos[rs], settled.quat[rs],
                                         control)
            bar.update(len(chunk))
        outcomes = iter(outcomes)
        for v, p, r in jobs:
            held = bool(settled.held[r])
            o = next(outcomes) if held else None
            values = (v, p, pairs[p, 0], pairs[p, 1], r, perts[r].seed, noise_seed[p, r], not held,
                      bool(o and o.success), bool(o and o.contacts_ok), o.drift if o else np.nan, o.rotation if o else np.nan)
            for k, value in zip(rows, values):
                rows[k].append(value)
        bar.update(len(jobs) - len(run_jobs))
    bar.close()
    out = {k: np.asarray(v) for k, v in rows.items()}
    out.update({f"settle_{k}": np.asarray(v) for k, v in settle.items()})
    out["variants"] = np.asarray(names)
    out["pairs"] = pairs
    out["trajectories"] = np.stack([trajectories[n] for n in names])  # [V, P, steps, n_joints]
    out["grasp_posture"] = command  # commanded posture of each grasp, what the hand holds before the trajectory
    out["grasp_type"] = np.asarray(types)  # per grasp: the pair classes of the report
    out["thumb_opposed"] = np.asarray([thumb_opposed(scene.hand, t) for t in types])
    return out



class NoValidExecutions(NoResult):
    """Every regrasp execution was excluded (no start grasp held through the settle phase): no result."""


def require_executions(results: Mapping[str, np.ndarray]) -> None:
    """Raise :class:`NoValidExecutions` naming the execution count and why the settles failed, counted,
    when every execution of ``results`` (:func:`run_experiment`) is excluded."""
    excluded = np.asarray(results["excluded"], dtype=bool)
    if len(excluded) and not excluded.all():
        return
    failed = ~np.asarray(results["settle_held"], dtype=bool)
    loose = failed & ~np.asarray(results["settle_contacts_ok"], dtype=bool)
    moved = failed & ~loose
    drift, rotation = np.asarray(results["settle_drift"])[moved], np.asarray(results["settle_rotation"])[moved]
    raise NoValidExecutions(
        f"all {len(excluded)} regrasp executions are excluded: no start grasp held through the settle phase "
        f"({int(failed.sum())} of {failed.size} settles (start grasp x run) failed: {int(loose.sum())} x not pinched, "
        f"{int(moved.sum())} x pinched but moved past regrasp.protocol.max_drift / max_rotation"
        + (f", largest drift {1000 * drift.max():.1f} mm, rotation {np.degrees(rotation.max()):.1f} deg" if moved.any() else "")
        + "): there is no result to report")
