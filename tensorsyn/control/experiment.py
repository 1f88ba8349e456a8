"""The chapter-4 experiment driver: force-control episodes on force tasks, scored one row per episode.

:class:`ForceExperimentRunner` takes built components (Hydra builds them from ``conf/force.yaml``):
a task factory (``task(obj=..., experiment=...)`` returning a :class:`~tensorsyn.control.world.ForceWorld`,
e.g. a partial ``tasks.force.ForceTask``), a
policy factory (a partial :class:`~tensorsyn.control.SynergyForcePolicy`), a controller factory
(a partial :class:`~tensorsyn.control.GraspSizeController`), a logger and an output directory.
The task is used only through the members :class:`~tensorsyn.control.world.ForceWorld` declares
(``environment``, ``set_grasp``, ``measure``, ``pause``, ``retreat``, ...); this module never imports tasks/.

Methods (:mod:`tensorsyn.control.methods`, ``conf/force_method/``, in ``runner.strategies`` by name):
``feedback`` (grasp + release, thesis 4.2.3), ``no_release`` (the same controller without the
release logic), ``open_loop`` (a fixed grasp size from the dataset, no force feedback) and
``open_loop_tight`` (the same at the tightest grasp size the controller may command, g_min). g_c,
the contact aperture, is where the episode's decoded posture family puts the grasp type's contact
points (pads) the prop's width apart, so the prop, centred between them, is touched at g_c.

Scores (per episode): ``valid`` (the prop moved less than ``pre_contact_tolerance`` before the
first hand contact: otherwise the set-up failed, not the method), ``success`` (never dropped, and
released onto the support or into the person's hand without being thrown: ``thrown`` is a
``post_release_speed`` above ``max_release_speed``), ``dropped``, ``slip_mm`` (largest
displacement of the object in the hand frame while carried), ``peak_normal_n`` (largest mean
normal force on the grasp's fingertips, noise-free), ``release_time_s`` (from the RELEASE switch,
or the open-loop opening, to the last hand-object contact), ``post_release_speed`` (largest
object speed in the 0.5 s after that: a thrown object is fast), ``false_release`` (RELEASE entered
while the object was carried), ``drop_mass_kg`` (the object's mass when it first slipped more
than ``drop_slip``: coins) and ``physics_error`` (a diverging step ends the episode; the step and
phase are logged and kept in ``physics_error_at``).
"""

from __future__ import annotations

import json
import logging
import math
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase

from tensorsyn.control.calibration import RecordedGrasp, recorded_grasp
from tensorsyn.control.grasp_size import RELEASE, GraspSizeController
from tensorsyn.control.keys import APERTURE_TABLE, F_HIGH, F_LOW, F_NORMAL, F_TANGENTIAL, GRASP_SIZE, GRASP_STATE, GRASP_TYPE, POSTURE
from tensorsyn.control.methods import ForceMethod
from tensorsyn.control.plots import plot_signals
from tensorsyn.control.policy import SynergyForcePolicy
from tensorsyn.control.results import results_table, summary, write_report
from tensorsyn.control.world import ForceWorld
from tensorsyn.data import DatasetError
from tensorsyn.hands import HandKinematics
from tensorsyn.runs import atomic_write_text
from tensorsyn.sim.osc import UnreachablePose
from tensorsyn.synergy.keys import SYNERGY_Z

log = logging.getLogger(__name__)

LATENTS = ("prior", "dataset")
SIGNALS = ("time", "f_n", "f_t", "f_n_filtered", "f_t_filtered", "f_low", "f_high", "grasp_size", "state",
           "slip_mm", "contact", "object_z", "speed", "mass")
LOGGED = ("f_n", "f_n_filtered", "f_t_filtered", "f_low", "f_high", "grasp_size", "state", "slip_mm")


def contact_grasp_size(hand, postures: torch.Tensor, sizes: torch.Tensor, tip_distance: float) -> float:
    """The grasp-size condition whose decoded posture puts the grasp-size fingertips ``tip_distance``
    apart, interpolated over decoded ``postures`` [n, n_joints] at ``sizes`` [n]."""
    gap = HandKinematics(hand).grasp_size(postures.to(torch.float64)).numpy()
    order = np.argsort(gap)
    return float(np.interp(tip_distance, gap[order], sizes.numpy()[order]))


def pre_contact_movement(object_pos: np.ndarray, start: np.ndarray, contact: np.ndarray) -> float:
    """Largest distance (m) of the object from its ``start`` position [3] up to and including the
    first step with a hand contact: ``object_pos`` [T, 3], ``contact`` [T] bool. A prop that moves
    before the hand touches it fell or was pushed by the set-up, not by the method."""
    first = int(np.argmax(contact)) if np.any(contact) else len(contact) - 1
    if len(object_pos) == 0:
        return 0.0
    return float(np.linalg.norm(object_pos[:first + 1] - start, axis=-1).max())


def release_speed(time: np.ndarray, contact: np.ndarray, speed: np.ndarray, release_start: float | None,
                  window: float = 0.5) -> float:
    """Largest object speed (m/s) within ``window`` seconds after the last hand contact that follows
    ``release_start`` (the RELEASE switch or the open-loop opening); NaN if the hand never let go.
    A placed object stays near zero, a thrown one is fast."""
    if release_start is None or not np.any(contact):
        return float("nan")
    last = int(np.flatnonzero(contact)[-1])
    if time[last] < release_start or last == len(time) - 1:
        return float("nan")
    after = (time > time[last]) & (time <= time[last] + window)
    return float(speed[after].max()) if np.any(after) else float("nan")


def pad_gap(hand, grasp_type: str, postures: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(gap, opposition) of the grasp type's contact points (pads) for ``postures`` [..., n_joints]:
    the distance (m) between the mean thumb-side and the mean finger-side pad, and the smaller of
    the two sides' mean outward normals' cosines with the axis towards the other side (1: the pads
    face each other across the gap; 0 or less: they cannot squeeze anything between them)."""
    contacts = hand.grasp_type_specs[grasp_type].contacts
    pts, normals = HandKinematics(hand).points(postures.to(torch.float64), list(contacts))
    sides = torch.tensor(list(contacts.values()))
    neg, pos = pts[..., sides < 0, :].mean(-2), pts[..., sides > 0, :].mean(-2)
    gap = (pos - neg).norm(dim=-1)
    axis = (pos - neg) / gap.clamp_min(1e-9).unsqueeze(-1)
    n_neg, n_pos = normals[..., sides < 0, :].mean(-2), normals[..., sides > 0, :].mean(-2)
    facing = torch.minimum((n_neg * axis).sum(-1) / n_neg.norm(dim=-1).clamp_min(1e-9),
                           -(n_pos * axis).sum(-1) / n_pos.norm(dim=-1).clamp_min(1e-9))
    return gap, facing


def pad_contact_aperture(hand, grasp_type: str, postures: torch.Tensor, apertures: torch.Tensor, width: float) -> float:
    """The fingertip aperture (m) at which the grasp type's contact points (the pads, thumb side
    against finger side) of a decoded posture family are ``width`` apart: where the family first
    touches a prop of that width. ``postures`` [n, n_joints] and ``apertures`` [n] tabulate the
    family; the gap is interpolated (clamped at the family's ends)."""
    gap = pad_gap(hand, grasp_type, postures)[0].numpy()
    order = np.argsort(gap)
    return float(np.interp(width, gap[order], apertures.double().numpy()[order]))


def admissible(hand, grasp_type: str, families: torch.Tensor, width: float, squeeze: float, clearance: float,
               min_facing: float) -> torch.Tensor:
    """[B] bool: which decoded posture families [B, n, n_joints] can grasp a prop ``width`` wide
    between the grasp type's pads: the family opens the pads to at least ``width + clearance`` (the
    hand approaches without touching), closes them to at most ``width - squeeze`` (room to build
    grip after contact), and where the pads are ``width`` apart they face each other (opposition
    cosine of :func:`pad_gap` at least ``min_facing``)."""
    gap, facing = pad_gap(hand, grasp_type, families)
    at_contact = (gap - width).abs().argmin(-1, keepdim=True)
    return ((gap.max(-1).values >= width + clearance) & (gap.min(-1).values <= width - squeeze)
            & (facing.gather(-1, at_contact).squeeze(-1) >= min_facing))


class NoAdmissibleLatent(ValueError):
    """No latent point to run: the one prior sample's pads cannot open past the prop (the hand
    cannot be set around it), or no sample of a search can grasp it. The thesis decodes one prior
    sample per grasp (4.2.3), so this is the method's failure: a valid row with ``success: 0`` and
    the reason in ``grasp_failure``, counted, never excluded."""


class MissingPrerequisite(DatasetError):
    """An experiment needs a grasp type, object or side the dataset lacks: found before any physics
    (a :class:`DatasetError`: the launcher prints it as one line)."""


class ForceExperimentRunner:
    """Runs every (experiment, prop, method, seed) episode, the ``methods`` named in turn (each the
    strategy of that name in ``strategies``, :mod:`tensorsyn.control.methods`), and writes
    ``results.json`` (one row per episode), ``results.md`` and, with ``plots``, a Figure 4.7-style
    plot per episode.

    Episode parameters (metres, newtons, seconds): the latent point (``latent: prior``) is one seeded
    prior sample (``candidates: 1``, the thesis) or the first of ``candidates`` prior samples whose
    family is :func:`admissible` for the prop (pads open to its width + ``clearance``, close to its
    width - ``squeeze``, facing each other with cosine >= ``min_facing``, and their squeeze opposed
    within ``max_misalignment`` degrees on the seated prop; the rejections are in each row's
    ``latent_rejections``, the test's verdict on the point used in ``latent_admissible``: the one
    sample runs even when it fails it); a sample that cannot open past the prop, or a search with
    no admissible family, is a failed episode (:class:`NoAdmissibleLatent`); the hand opens where
    the family's pads are the width + ``clearance`` apart (g_open), the controller may close to
    g_c - ``squeeze_range`` (= g_min, g_c: the contact aperture, see the module docstring) and open
    (releasing) to the family's widest aperture (= g_max); a release is complete after ``released_steps``
    samples of filtered normal force under ``released_force`` or after ``release_timeout``; the hand then opens to g_max and retreats.
    """

    def __init__(self, *, task: Callable[..., ForceWorld], policy: Callable[..., SynergyForcePolicy],
                 controller: Callable[..., GraspSizeController], methods: Sequence[str],
                 strategies: Mapping[str, ForceMethod], seeds: Sequence[int],
                 latent: str, candidates: int, clearance: float, squeeze: float, min_facing: float, max_misalignment: float, squeeze_range: float, released_force: float, released_steps: int,
                 release_timeout: float, max_release_speed: float, drop_slip: float, place_tolerance: float, handover_tolerance: float,
                 pre_contact_tolerance: float, touch_force: float, plots: bool, logger=None, out_dir: str | Path | None = None):
        bad = [m for m in methods if m not in strategies]
        if bad:
            raise ValueError(f"runner.methods: {bad} not in runner.strategies {sorted(strategies)} (conf/force_method/)")
        if latent not in LATENTS:
            raise ValueError(f"runner.latent={latent!r}: expected one of {LATENTS}")
        self.task, self.policy, self.controller = task, policy, controller
        self.methods, self.seeds, self.latent = list(methods), [int(s) for s in seeds], latent
        self.strategies = {m: strategies[m] for m in self.methods}
        if candidates < 1 or clearance <= 0 or squeeze < 0:
            raise ValueError(f"runner.candidates={candidates} must be >= 1, runner.clearance={clearance} > 0, "
                             f"runner.squeeze={squeeze} >= 0")
        self.candidates, self.clearance, self.squeeze, self.min_facing = int(candidates), float(clearance), float(squeeze), float(min_facing)
        self.squeeze_range, self.max_misalignment = float(squeeze_range), float(max_misalignment)
        self.released_force, self.released_steps, self.release_timeout = float(released_force), int(released_steps), float(release_timeout)
        self.max_release_speed = float(max_release_speed)
        self.drop_slip, self.place_tolerance, self.handover_tolerance = float(drop_slip), float(place_tolerance), float(handover_tolerance)
        self.pre_contact_tolerance, self.touch_force = float(pre_contact_tolerance), float(touch_force)
        self.plots, self.logger = bool(plots), logger
        self.out_dir = Path(out_dir) if out_dir is not None else None

    # ---- the experiment set ------------------------------------------------------------------------
    def run(self, model, experiments: Mapping[str, Any], props: Mapping[str, Any], td: TensorDictBase,
            manifest: dict, only_props: Sequence[str] | None = None) -> list[dict]:
        """All episodes; ``experiments`` maps names to ``ForceExperiment``-like objects (``name``,
        ``props``, ``grasp_type``, ``for_prop(prop)``: the experiment as run on that prop, e.g. with its
        own grasp type), ``props`` prop names to ObjectSpecs; ``only_props`` restricts every experiment
        to those props."""
        rows = []
        for exp, prop, recorded in self.prerequisites(experiments, props, td, manifest, only_props, model):
            obj = props[prop]
            task = self.task(obj=obj, experiment=exp)
            for method in self.methods:
                for seed in self.seeds:
                    controller = self.strategies[method].controller(self.controller, task.sensors.n_tips, task.grasp_tips)
                    policy = self.policy(model=model, controller=controller, grasp_type=exp.grasp_type,
                                         grasp_types=manifest["grasp_types"], hand=task.hand)
                    key = {"experiment": exp.name, "prop": prop, "grasp_type": exp.grasp_type, "method": method, "seed": seed}
                    try:
                        signals, metrics = self.episode(task, policy, method, recorded, seed)
                    except NoAdmissibleLatent as err:  # the method's sample cannot grasp: a failure, counted
                        log.warning("%s / %s / %s / seed %d: %s", exp.name, prop, method, seed, err)
                        rows.append({**key, "valid": True, "latent_admissible": False, "grasp_failure": str(err), **_NO_GRASP})
                        continue
                    except UnreachablePose as err:  # the set-up failed, not the method
                        log.warning("%s / %s / %s / seed %d: %s", exp.name, prop, method, seed, err)
                        rows.append({**key, "valid": False, "invalid_reason": f"unreachable pose: {err}", **_FAILED_SETUP})
                        continue
                    row = {**key, **metrics, **({"gain": controller.gain} if controller is not None else {})}
                    row.update(task.tracking_error())  # an arm: how well it followed the waypoints (the welded wrist: none)
                    self._log(row, signals)
                    if self.plots and self.out_dir is not None:
                        row["plot"] = str(plot_signals(
                            signals, self.out_dir / "plots" / f"{exp.name}_{prop}_{method}_s{seed}.png",
                            f"{exp.name} / {prop} ({obj.mass * 1000:.0f} g) / {method}"
                            + (f" (G = {controller.gain:g})" if controller is not None else "") + f" / seed {seed}"))
                    rows.append(row)
        if self.out_dir is not None:
            atomic_write_text(self.out_dir / "results.md", results_table(rows))
            atomic_write_text(self.out_dir / "results.json", json.dumps(rows, indent=2))
            write_report(rows, self.out_dir)
        return rows

    def summary(self, rows: list[dict]) -> dict[str, float]:
        return summary(rows, self.methods)

    @staticmethod
    def prerequisites(experiments: Mapping[str, Any], props: Mapping[str, Any], td: TensorDictBase, manifest: dict,
                      only_props: Sequence[str] | None = None, model=None) -> list[tuple[Any, str, RecordedGrasp]]:
        """(experiment as run on the prop, prop, its recorded grasp) of every (experiment, prop) :meth:`run`
        runs, before any physics: every prop must exist and the dataset must hold a verified grasp of the
        experiment's type for it (:func:`recorded_grasp`); one error names every one that does not. A
        ``model`` must have been trained on every grasp type asked (``SynergyModel.check_support``)."""
        plan, missing = [], []
        for experiment in experiments.values():
            for prop in [p for p in experiment.props if only_props is None or p in only_props]:
                exp = experiment.for_prop(prop)
                try:
                    plan.append((exp, prop, recorded_grasp(td, manifest, exp.grasp_type, props[prop])))
                except KeyError as err:  # not a prop
                    missing.append(f"{exp.name}: prop {prop!r}: {err.args[0]}")
                except ValueError as err:
                    missing.append(f"{exp.name}: {err}")
        if missing:
            raise MissingPrerequisite(f"the force experiments need what the dataset (hand {manifest.get('hand')!r}) or "
                                      f"the props lack, {len(missing)} of {len(plan) + len(missing)} (experiment, prop): "
                                      + "; ".join(missing))
        if model is not None:
            model.check_support({GRASP_TYPE: (manifest["grasp_types"], [exp.grasp_type for exp, _, _ in plan])})
        return plan

    def _log(self, row: dict, signals: dict[str, np.ndarray]) -> None:
        if self.logger is None:
            return
        tag = f"{row['experiment']}/{row['prop']}/{row['method']}/s{row['seed']}"
        for k in range(len(signals["time"])):
            for key in LOGGED:
                if math.isfinite(signals[key][k]):
                    self.logger.log_scalar(f"{tag}/{key}", float(signals[key][k]), step=k)
        for key, value in row.items():
            if isinstance(value, (int, float, bool)):
                self.logger.log_scalar(f"{tag}/metric/{key}", float(value), step=0)

    # ---- one episode -------------------------------------------------------------------------------
    def _squeeze(self, task: ForceWorld) -> float:
        """The experiment's ``squeeze`` where it sets one, else ``runner.squeeze``."""
        own = task.experiment.squeeze
        return self.squeeze if own is None else float(own)

    def _latent(self, task: ForceWorld, policy: SynergyForcePolicy, recorded: RecordedGrasp, seed: int) -> tuple[torch.Tensor, int, bool]:
        """(latent point [1, latent_dim], prior samples rejected, whether it is admissible). ``prior``:
        the first of ``candidates`` seeded N(0, I) samples whose decoded family is :func:`admissible`
        for the prop and whose squeeze at contact is opposed: the task's ``squeeze_misalignment``
        (degrees between the thumb side's and the fingers' contact normals on the seated prop) at
        most ``max_misalignment``. ``candidates: 1`` (the thesis' one sample, also the first
        candidate of a search) keeps the sample even when it fails that test, so the episode shows
        what it does, unless its pads cannot open past the prop (the hand cannot be set around it).
        Raises :class:`NoAdmissibleLatent`, naming the prop and the failed tests, when nothing is
        kept. ``dataset``: the recorded grasp's posterior mean."""
        if self.latent == "dataset":
            return policy.encode(recorded.posture[None], torch.tensor([recorded.grasp_size])), 0, True
        z = policy.sample_prior(self.candidates, torch.Generator().manual_seed(seed))
        families = policy.postures(TensorDict({SYNERGY_Z: z}, [len(z)]), policy.conditions.expand(len(z), -1))
        squeeze = self._squeeze(task)
        width = task.obj.side_width(task.obj.sides[0])
        ok = admissible(task.hand, policy.grasp_type_name, families, width, squeeze, self.clearance, self.min_facing)
        gap = pad_gap(task.hand, policy.grasp_type_name, families)[0]
        at_contact = (gap - width).abs().argmin(-1)
        misaligned = []
        for i in torch.nonzero(ok)[:, 0].tolist():
            angle = task.squeeze_misalignment(families[i, at_contact[i]], policy.grasp_type_name, recorded.rotation.numpy())
            if angle <= self.max_misalignment:
                return z[i:i + 1], i, True
            misaligned.append(f"{angle:.0f}")
        if self.candidates == 1 and float(gap[0].max()) > width:
            return z, 0, False
        raise NoAdmissibleLatent(f"{int(ok.sum())} of runner.candidates={self.candidates} prior samples pass the "
                                 f"open/close/facing test, none of them the squeeze test (misalignment "
                                 f"{', '.join(misaligned) or '-'} deg); widest pad gap {float(gap.max()):.3f} m: none "
                                 f"decodes a {policy.grasp_type_name!r} family that opens to prop {task.obj.name!r}'s width "
                                 f"{width:.3f} m + runner.clearance={self.clearance} and closes to it - squeeze={squeeze} "
                                 f"with facing pads (runner.min_facing={self.min_facing}) whose squeeze is opposed "
                                 f"(runner.max_misalignment={self.max_misalignment} deg)")

    def _start(self, task: ForceWorld, policy: SynergyForcePolicy, method: ForceMethod, recorded: RecordedGrasp, seed: int):
        """Latent point, grasp-size limits and the reset environment. The hand opens where the
        family's pads are the prop's width + ``clearance`` apart (further, 5 mm at a time, until the
        pre-grasp hand clears the prop)."""
        z, rejected, fits = self._latent(task, policy, recorded, seed)
        td = policy.reset(z, torch.zeros(1))
        width = task.obj.side_width(task.obj.sides[0])
        if policy.aperture:  # grasp sizes are fingertip apertures; contact where this family's pads span the prop
            lo, hi = (float(v) for v in policy.aperture_range(td)[0])
            family, apertures = policy.postures(td, policy.conditions[None])[0], td.get(APERTURE_TABLE)[0]

            def aperture_at(gap: float) -> float:
                return pad_contact_aperture(task.hand, policy.grasp_type_name, family, apertures, gap)
            g_contact = aperture_at(width)
            g_fixed = g_contact - (recorded.tip_distance - recorded.grasp_size)  # the recorded grasp's squeeze
        else:
            sizes = policy.conditions
            g_contact = contact_grasp_size(task.hand, policy.postures(td, sizes[None])[0], sizes, recorded.tip_distance)
            g_fixed, lo, hi = g_contact - (recorded.tip_distance - recorded.grasp_size), float(sizes[0]), float(sizes[-1])

            def aperture_at(gap: float) -> float:
                return g_contact + gap - width
        g_min = max(lo, g_contact - self.squeeze_range)
        g_fixed = method.fixed_grasp_size(g_fixed, g_min)
        env = task.environment(seed)
        clearance = self.clearance
        for _ in range(5):
            g_open = max(min(aperture_at(width + clearance), hi), g_contact + 1e-4)
            if policy.feedback:  # starts at g_open; a release may open the hand as far as the family goes
                policy.controller.set_limits(g_min, max(hi, g_open))
            td = policy.reset(z, torch.tensor([g_open]))
            contact, start = policy.postures(td, policy.condition(td, torch.tensor([[g_contact, g_open]])))[0]
            task.set_grasp(contact, policy.grasp_type_name, recorded.rotation.numpy(), start)
            env.random_state.seed(seed)
            ts = env.reset()
            if task.penetration(env.physics) < 0.002:
                break
            clearance += 0.005
        return env, ts, td, dict(g_contact=g_contact, g_open=g_open, g_fixed=g_fixed, g_min=g_min, g_max=max(hi, g_open),
                                 latent_rejections=rejected, latent_admissible=fits)

    def episode(self, task: ForceWorld, policy: SynergyForcePolicy, method: str, recorded: RecordedGrasp,
                seed: int) -> tuple[dict[str, np.ndarray], dict[str, float]]:
        """One episode from the ``recorded`` grasp: (per-step signals, metrics)."""
        strategy = self.strategies[method]
        env, ts, td, sizes = self._start(task, policy, strategy, recorded, seed)
        physics = env.physics
        feedback = policy.feedback
        rows: dict[str, list] = {k: [] for k in SIGNALS}
        phases: list[str] = []
        start_pos = task.measure(physics)["object_pos"]
        positions: list[np.ndarray] = []
        ref, slip = None, 0.0
        switch_t = open_t = last_contact_t = None
        quiet, released, false_release = 0, False, False
        carried = task.carried_phases
        drop_mass = None
        at_close = at_lift = None   # (grasp tips touching, their mean normal force, prop rise) when the phase ends
        error, step = None, 0
        while not task.done() and ts is not None and not ts.last():
            if task.diverged(physics):
                error = "the simulation diverged"
                break
            if strategy.inputs(td, task, ts.observation, sizes) and open_t is None:
                open_t = task.time
            td = policy(td)
            releasing = feedback and policy.controller.release and int(td.get(GRASP_STATE)[0]) == RELEASE
            if releasing and switch_t is None:
                switch_t = task.time
                false_release = task.phase in carried
            if releasing and not released:
                quiet = quiet + 1 if float(td.get(F_NORMAL)[0]) < self.released_force else 0
                if quiet >= self.released_steps or task.time - switch_t > self.release_timeout:
                    released = True  # the hand opens fully: eq 4.3 alone stalls as f_n -> 0 (a thumb left at 0.09 N)
                    td.set(GRASP_SIZE, torch.full_like(td.get(GRASP_SIZE), policy.controller.g_max))
                    task.retreat(physics)
                else:
                    task.pause(True)
            try:
                ts = env.step(task.posture_to_ctrl(td.get(POSTURE)[0].numpy()))
            except Exception as err:  # dm-control's PhysicsError (MuJoCo warnings): a failed episode, not a crash
                if type(err).__name__ != "PhysicsError":
                    raise
                error = str(err)
                break
            step += 1
            m = task.measure(physics)
            phase = task.phase
            if at_close is None and phase != "close":
                at_close = _touch(m, start_pos, self.touch_force)
            if at_lift is None and phase not in ("close", "lift", "let_go"):
                at_lift = _touch(m, start_pos, self.touch_force)
            positions.append(m["object_pos"])
            if phase in carried:
                ref = m["pos_in_hand"] if ref is None else ref
                slip = max(slip, float(np.linalg.norm(m["pos_in_hand"] - ref)))
                if slip > self.drop_slip and drop_mass is None:
                    drop_mass = m["mass"]
            if m["contact"]:
                last_contact_t = task.time
            phases.append(phase)
            for key, value in (("time", task.time), ("f_n", m["f_n"]), ("f_t", m["f_t"]),
                               ("f_n_filtered", _get(td, F_NORMAL)), ("f_t_filtered", _get(td, F_TANGENTIAL)),
                               ("f_low", _get(td, F_LOW)), ("f_high", _get(td, F_HIGH)),
                               ("grasp_size", _get(td, GRASP_SIZE)), ("state", _get(td, GRASP_STATE, 0.0)),
                               ("slip_mm", 1000 * slip), ("contact", m["contact"]), ("object_z", m["object_pos"][2]),
                               ("speed", m["speed"]), ("mass", m["mass"])):
                rows[key].append(float(value))
        signals = {k: np.asarray(v) for k, v in rows.items()}
        signals["phase"] = np.asarray(phases)
        free = len(signals["contact"]) > 0 and not bool(signals["contact"][-1])
        release_start = switch_t if switch_t is not None else open_t  # the RELEASE switch or the open-loop opening
        release_time = (last_contact_t - release_start) if (release_start is not None and last_contact_t is not None
                                                           and last_contact_t >= release_start and free) else float("nan")
        pre_contact = pre_contact_movement(np.asarray(positions).reshape(-1, 3), start_pos, signals["contact"] > 0)
        dropped = slip > self.drop_slip or error is not None
        speed = release_speed(signals["time"], signals["contact"] > 0, signals["speed"], release_start)
        thrown = bool(speed > self.max_release_speed)  # NaN (never let go) is not a throw
        touching = np.flatnonzero(signals["contact"] > 0)
        final = np.asarray(positions[-1]) if positions else start_pos
        let_go = np.asarray(positions[touching[-1]]) if len(touching) else final
        on_target = error is None and task.on_target(let_go, final, self.place_tolerance, self.handover_tolerance)
        metrics = {
            "valid": pre_contact < self.pre_contact_tolerance,
            "success": float(free and on_target and not dropped and not thrown),
            "thrown": float(thrown),
            "dropped": float(dropped),
            "released": float(free),
            "on_target": float(on_target),
            "false_release": float(false_release),
            "slip_mm": 1000 * slip,
            "pre_contact_mm": 1000 * pre_contact,
            "peak_normal_n": float(np.nanmax(signals["f_n"])) if len(signals["f_n"]) else float("nan"),
            "release_time_s": float(release_time),
            "post_release_speed": speed,
            "final_mass_kg": float(task.measure(physics)["mass"]) if error is None else float(rows["mass"][-1] if rows["mass"] else "nan"),
            "drop_mass_kg": float("nan") if drop_mass is None else drop_mass,
            "physics_error": error is not None,
            "close_tips": at_close[0] if at_close else float("nan"),
            "close_normal_n": at_close[1] if at_close else float("nan"),
            "close_rise_mm": at_close[2] if at_close else float("nan"),
            "lift_tips": at_lift[0] if at_lift else float("nan"),
            "lift_rise_mm": at_lift[2] if at_lift else float("nan"),
            **sizes,
        }
        if not metrics["valid"]:  # "<kind>: <detail>", counted by kind (results.require_valid_episodes)
            metrics["invalid_reason"] = (f"pre-contact movement: the prop moved {1000 * pre_contact:.1f} mm before the first "
                                         f"hand contact (pre_contact_tolerance {1000 * self.pre_contact_tolerance:.1f} mm)")
        if error is not None:
            metrics["physics_error_at"] = f"step {step}, {task.phase}, t={task.time:.2f}s: {error}"
            log.warning("physics error in %s / %s / %s / seed %d at %s", task.experiment.name, task.obj.name, method,
                        seed, metrics["physics_error_at"])
        return signals, metrics


_FAILED_SETUP = {"success": 0.0, "thrown": float("nan"), "dropped": float("nan"), "released": float("nan"), "on_target": float("nan"),
                 "false_release": 0.0, "slip_mm": float("nan"), "pre_contact_mm": float("nan"),
                 "peak_normal_n": float("nan"), "release_time_s": float("nan"), "post_release_speed": float("nan"),
                 "drop_mass_kg": float("nan"), "final_mass_kg": float("nan"), "physics_error": False}
# an episode whose latent cannot grasp the prop: nothing held, nothing dropped or released
_NO_GRASP = {**_FAILED_SETUP, "thrown": 0.0, "dropped": 0.0, "released": 0.0, "on_target": 0.0, "drop_mass_kg": 0.0}


def _touch(m: dict, start: np.ndarray, force: float) -> tuple[int, float, float]:
    """(grasp fingertips pressing the prop with more than ``force`` N, their mean normal force (N),
    the prop's rise above its start (mm)) from one step's measurements."""
    normals = np.asarray(m["tip_normals"])
    return int((normals > force).sum()), float(normals.mean()), 1000 * float(m["object_pos"][2] - start[2])


def _get(td: TensorDictBase, key, default: float = float("nan")) -> float:
    value = td.get(key, None)
    return default if value is None else float(value.reshape(-1)[0])
