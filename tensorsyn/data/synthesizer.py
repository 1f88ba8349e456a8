"""The precision-grasp dataset synthesizer (replaces the thesis' teleoperated datasets).

For every grasp type x object x graspable side (a "cell") it solves batched grasp IK
(:mod:`tensorsyn.data.grasp_ik`) as an operator repeats a grasp: up to ``habits`` ways of approaching
the object are tried (a spin about its side axis, uniform in +-``ik.spin_noise``), the first within
the IK tolerances that also holds in physics becomes the cell's habit (an operator keeps an approach
that works), and ``grasps_per_cell - 1`` repeats of it are solved with
small per-repeat noise (``ik.repeat_spin_noise``; ``ik.rest_noise`` on the idle fingers' type pose).
A cell's grasps are the habit and its repeats within tolerance, so they differ by a person's
repeat-to-repeat variation, not across the joint ranges (``habits: null``: independent tries with a
uniform spin each, the first feasible ``grasps_per_cell`` kept, generator precision-synth-3's scheme). and checks each of them in MuJoCo physics
(:mod:`tensorsyn.data.verify`); a candidate whose start state penetrates deeper than
``verify.max_penetration`` is rejected before simulation and not kept. Cells where no attempt meets the tolerances (a type the hand cannot
form on that object) are reported and skipped, never forced. Same seed -> bit-identical dataset.
The IK length tolerances are scaled to the hand's size (:mod:`tensorsyn.data.tolerances`; the Shadow
hand's are the configured ones); the report's yield table counts each cell's tries, IK-feasible tries,
candidates and verified grasps, and the tries each IK or physics check rejected (:mod:`tensorsyn.data.yields`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Callable

import numpy as np
import torch
from tensordict import TensorDict
from tqdm.auto import tqdm

from tensorsyn.data import schema
from tensorsyn.data.grasp_ik import IK_CHECKS, GraspIK, IKConfig, IKProblem
from tensorsyn.data.shards import ShardDir
from tensorsyn.data.tolerances import EffectiveTolerances, ToleranceScaling, effective_tolerances
from tensorsyn.data.verify import VERIFY_CHECKS, GraspVerifier, VerifyConfig, VerifyResult
from tensorsyn.data.yields import CellYield, check_bounds, count_cell_yields, format_yields, type_summary, yield_rows
from tensorsyn.hands import HandKinematics, HandSpec
from tensorsyn.objects import ObjectSet, ObjectSpec
from tensorsyn.physics import PhysicsOptions
from tensorsyn.rotations import canonical, matrix_to_quat

GENERATOR_VERSION = "precision-synth-5"
_IK_FIELDS = ("posture", "command", "position", "rotation", "feasible", "checks")  # what synthesis keeps of an IK batch


@dataclass
class SynthesisConfig:
    """What to generate. ``habits`` approaches are tried per cell, the first within the IK tolerances
    that holds in physics is repeated up to ``grasps_per_cell`` times; ``habits=None``: ``attempts_per_grasp`` independent IK
    tries for every wanted grasp (generator precision-synth-3's scheme). ``tolerance_scaling``: the
    IK length tolerances scaled to the hand's size (:mod:`tensorsyn.data.tolerances`), None: absolute."""

    grasps_per_cell: int = 8
    attempts_per_grasp: int = 4
    habits: int | None = 16
    grasp_types: list[str] | None = None
    objects: list[str] | None = None
    ik_batch: int = 512
    ik: IKConfig = field(default_factory=IKConfig)
    verify: VerifyConfig = field(default_factory=VerifyConfig)
    tolerance_scaling: ToleranceScaling | None = field(default_factory=ToleranceScaling)

    def __post_init__(self) -> None:
        if isinstance(self.tolerance_scaling, dict) or hasattr(self.tolerance_scaling, "keys"):
            self.tolerance_scaling = ToleranceScaling(**dict(self.tolerance_scaling))
        if isinstance(self.ik, dict) or hasattr(self.ik, "keys"):
            self.ik = IKConfig(**dict(self.ik))
        if isinstance(self.verify, dict) or hasattr(self.verify, "keys"):
            self.verify = VerifyConfig(**dict(self.verify))
        self.grasp_types = list(self.grasp_types) if self.grasp_types is not None else None
        self.objects = list(self.objects) if self.objects is not None else None
        if self.grasps_per_cell < 1 or self.attempts_per_grasp < 1:
            raise ValueError("dataset.grasps_per_cell and dataset.attempts_per_grasp must be >= 1")
        if self.habits is not None and self.habits < 1:
            raise ValueError(f"dataset.habits must be >= 1 or null (independent tries), got {self.habits}")

    def tolerances(self, hand: HandSpec) -> EffectiveTolerances:
        """The IK settings ``hand`` is synthesized with (length tolerances scaled to its size)."""
        return effective_tolerances(hand, self.ik, self.tolerance_scaling)


@dataclass
class Cell:
    grasp_type: str
    obj: ObjectSpec
    side: str


@dataclass
class SynthesisReport:
    """What happened: per-cell yield (tries, IK-feasible, candidates, verified, rejections per check),
    cells without a candidate, the tolerances used and each check's bound."""

    cells: list[CellYield]
    infeasible: list[tuple[str, str, str]]
    tolerances: EffectiveTolerances | None = None
    bounds: dict[str, str] = field(default_factory=dict)

    @property
    def n_candidates(self) -> int:
        return sum(c.candidates for c in self.cells)

    @property
    def n_verified(self) -> int:
        return sum(c.verified for c in self.cells)


def enumerate_cells(hand: HandSpec, objects: ObjectSet, grasp_types: list[str] | None = None,
                    object_names: list[str] | None = None) -> list[Cell]:
    """Every grasp type x dataset object x side, optionally restricted to the named types/objects."""
    types = hand.grasp_type_names if grasp_types is None else list(grasp_types)
    if not types:
        raise ValueError("dataset.grasp_types is empty; use null for all of the hand's grasp types")
    schema.check_labels(types, hand.grasp_type_names, f"dataset.grasp_types for hand {hand.name!r} (conf/hand/{hand.name}.yaml)")
    chosen = [objects[n] for n in object_names] if object_names else objects.dataset_objects()
    return [Cell(t, o, s) for t in types for o in chosen for s in o.sides]


def _cached(checkpoint: ShardDir | None, name: str, compute: Callable[[], dict]) -> dict:
    """``compute()``, or the intact checkpoint shard ``name`` a killed run left (then not recomputed)."""
    if checkpoint is not None and checkpoint.done([name]):
        return checkpoint.load(name)
    out = compute()
    if checkpoint is not None:
        checkpoint.write(name, out)
    return out


def synthesize(hand: HandSpec, objects: ObjectSet, physics: PhysicsOptions, config: SynthesisConfig, seed: int,
               progress: bool = True,
               checkpoint: ShardDir | None = None) -> tuple[TensorDict, SynthesisReport]:
    """Generate and physics-verify the dataset. Returns all physics-checked grasps (``verified`` flags).

    With a ``checkpoint`` folder, every IK batch (with the generator state after it) and every
    verification chunk is saved as a shard, so a killed run rerun with the same folder resumes and
    gives the bit-identical dataset."""
    torch.set_num_threads(1)  # bit-for-bit reproducible reductions
    generator = torch.Generator().manual_seed(seed)
    cells = enumerate_cells(hand, objects, config.grasp_types, config.objects)
    tolerances = config.tolerances(hand)
    ik = GraspIK(hand, tolerances.ik)

    def solve_rows(row_cells: list[int], spin: torch.Tensor | None, stage: str) -> SimpleNamespace:
        """IK for one cell per row, in ``ik_batch`` shards named ``<stage>_<batch>``."""
        if not row_cells:
            n = hand.n_joints
            return SimpleNamespace(posture=torch.zeros(0, n), command=torch.zeros(0, n), position=torch.zeros(0, 3),
                                   rotation=torch.zeros(0, 3, 3), feasible=torch.zeros(0, dtype=torch.bool),
                                   checks=torch.zeros(0, len(IK_CHECKS), dtype=torch.bool))
        parts = []
        for start in tqdm(range(0, len(row_cells), config.ik_batch), desc=f"grasp IK ({stage})", disable=not progress):
            part = slice(start, start + config.ik_batch)
            batch = [cells[c] for c in row_cells[part]]

            def solve(batch=batch, part=part) -> dict:
                s = ik.solve(IKProblem([b.grasp_type for b in batch], [b.obj for b in batch], [b.side for b in batch],
                                       None if spin is None else spin[part]), generator)
                return {**{k: getattr(s, k) for k in _IK_FIELDS}, "generator": generator.get_state()}
            solution = _cached(checkpoint, f"{stage}_{start // config.ik_batch:05d}", solve)
            generator.set_state(solution.pop("generator"))
            parts.append(solution)
        return SimpleNamespace(**{k: torch.cat([p[k] for p in parts]) for k in _IK_FIELDS})

    def stored(rows: list[int]) -> tuple[torch.Tensor, ...]:
        """The rows' posture, command, position (float64 of the float32 stored) and quaternion."""
        idx = torch.tensor(rows, dtype=torch.long)
        posture, command, position, rotation = (getattr(solved_so_far(), k)[idx].float().double()
                                                for k in ("posture", "command", "position", "rotation"))
        return posture, command, position, canonical(matrix_to_quat(rotation.numpy())).astype(np.float32).astype(np.float64)

    def verify_rows(verifier: GraspVerifier, rows: list[int], row_cells: torch.Tensor, stage: str) -> VerifyResult:
        """Physics verification of the rows, in the verifier's own chunks (shards ``<stage>_<chunk>``),
        exactly as stored (float32), so a replay of a stored grasp reproduces its verdict."""
        posture, command, position, quat = stored(rows)
        chosen_cells = [cells[int(row_cells[i])] for i in rows]
        parts = []
        for start in range(0, len(rows), config.verify.chunk):
            part = slice(start, start + config.verify.chunk)

            def check(part=part) -> dict:
                r = verifier.verify([c.obj for c in chosen_cells[part]], [c.grasp_type for c in chosen_cells[part]],
                                    posture[part].numpy(), command[part].numpy(), position[part].numpy(), quat[part])
                return {k: torch.as_tensor(v) for k, v in dataclasses.asdict(r).items() if v is not None}
            parts.append(_cached(checkpoint, f"{stage}_{start // config.verify.chunk:05d}", check))
        result = VerifyResult(**{k: torch.cat([p[k] for p in parts]).numpy() for k in parts[0]})
        simulated.append((rows, result.checks))
        return result

    def report(dataset_rows: list[int], held: np.ndarray, infeasible=()) -> SynthesisReport:
        """The yield of every IK try so far (``cell_of_row``), the rows of the dataset and their verdicts."""
        ik_checks = solved_so_far().checks.numpy()
        was_simulated, physics_checks = np.zeros(len(ik_checks), bool), np.ones((len(ik_checks), len(VERIFY_CHECKS)), bool)
        for rows, checks in simulated:
            was_simulated[rows], physics_checks[rows] = True, checks
        counts = count_cell_yields([(c.grasp_type, c.obj.name, c.side) for c in cells], cell_of_row.numpy(), ik_checks,
                                   was_simulated, physics_checks, cell_of_row[dataset_rows].numpy(), held)
        return SynthesisReport(counts, list(infeasible), tolerances, bounds)

    bounds = check_bounds(tolerances.ik, config.verify)
    stages: list[SimpleNamespace] = []
    simulated: list[tuple[list[int], np.ndarray]] = []  # rows simulated in physics, their checks (the yield table)
    solved_so_far = lambda: SimpleNamespace(**{k: torch.cat([getattr(st, k) for st in stages]) for k in _IK_FIELDS})
    with GraspVerifier(hand, physics, config.verify) as verifier:
        if config.habits is None:  # independent tries, uniform spin: the first feasible ones of each cell
            row_cells = [c for c in range(len(cells)) for _ in range(config.grasps_per_cell * config.attempts_per_grasp)]
            stages.append(solve_rows(row_cells, None, "ik"))
            cell_of_row = torch.tensor(row_cells)
            keep = [torch.nonzero((cell_of_row == c) & stages[0].feasible).flatten()[: config.grasps_per_cell]
                    for c in range(len(cells))]
        else:  # an operator: the first approach (spin) that is within tolerance and holds, then its repeats
            first_cells = [c for c in range(len(cells)) for _ in range(config.habits)]
            habit_spin = config.ik.spin_noise * (2 * torch.rand(len(first_cells), generator=generator, dtype=torch.float64) - 1)
            stages.append(solve_rows(first_cells, habit_spin, "habit"))
            tried = torch.nonzero(stages[0].feasible).flatten().tolist()
            held = torch.zeros(len(first_cells), dtype=torch.bool)
            if tried:
                held[tried] = torch.as_tensor(verify_rows(verifier, tried, torch.tensor(first_cells), "habit_verify").held)
            ok = held.view(len(cells), config.habits)
            habit = {c: c * config.habits + int(ok[c].nonzero()[0]) for c in range(len(cells)) if ok[c].any()}
            repeat_cells = [c for c in habit for _ in range(config.grasps_per_cell - 1)]
            stages.append(solve_rows(repeat_cells, habit_spin[[habit[c] for c in repeat_cells]], "repeat"))
            cell_of_row = torch.tensor(first_cells + repeat_cells)
            repeat_rows = len(first_cells) + torch.arange(len(repeat_cells))
            keep = [torch.cat([torch.tensor([habit[c]]), repeat_rows[(cell_of_row[repeat_rows] == c) & stages[1].feasible]])
                    if c in habit else torch.zeros(0, dtype=torch.long) for c in range(len(cells))]
        chosen, infeasible = [], []
        for c, cell in enumerate(cells):
            if len(keep[c]) == 0:
                infeasible.append((cell.grasp_type, cell.obj.name, cell.side))
            chosen.extend(keep[c].tolist())
        if not chosen:
            raise RuntimeError("grasp synthesis: no cell produced a grasp within the IK tolerances (or one that held)\n"
                               + format_yields(report([], np.zeros(0, bool)).cells, bounds))
        result = verify_rows(verifier, chosen, cell_of_row, "verify")
    # The start-penetration pre-check (``verify.max_penetration``) rejects a candidate before any
    # simulation, as the IK tolerances do: such rows are not candidates of the dataset.
    admitted = result.penetration <= config.verify.max_penetration
    chosen = [row for row, ok in zip(chosen, admitted) if ok]
    result = VerifyResult(**{k: v[admitted] for k, v in dataclasses.asdict(result).items() if v is not None})
    posture, command, position, quat = stored(chosen)
    chosen_cells = [cells[int(cell_of_row[i])] for i in chosen]
    fk = HandKinematics(hand)
    measured = torch.as_tensor(result.measured_posture)
    object_names = objects.names()
    td = TensorDict({
        schema.POSTURE: command.float(),
        schema.MEASURED_POSTURE: measured.float(),
        schema.START_POSTURE: posture.float(),
        schema.CONTACT_POSTURE: measured.float(),
        schema.GRASP_TYPE: schema.one_hot([c.grasp_type for c in chosen_cells], hand.grasp_type_names),
        schema.OBJECT_SHAPE: torch.nn.functional.one_hot(torch.tensor([c.obj.shape_index for c in chosen_cells]), len(schema.OBJECT_SHAPES)).float(),
        schema.OBJECT_SIZE: torch.tensor([c.obj.size_value for c in chosen_cells], dtype=torch.float32),
        schema.SIDE_SIZE: torch.tensor([c.obj.side_width(c.side) for c in chosen_cells], dtype=torch.float32),
        schema.GRASP_SIZE: fk.grasp_size(command.double()).float(),
        schema.OBJECT_GRASP_SIZE: fk.grasp_size(measured.double()).float(),
        schema.POSITION: position.float(),
        schema.ROTATION: torch.as_tensor(quat, dtype=torch.float32),
        schema.OBJECT_ID: torch.tensor([object_names.index(c.obj.name) for c in chosen_cells]),
        schema.SIDE_ID: torch.tensor([c.obj.sides.index(c.side) for c in chosen_cells]),
        schema.VERIFIED: torch.as_tensor(result.held),
        schema.START_PENETRATION: torch.as_tensor(result.penetration, dtype=torch.float32),
    }, batch_size=[len(chosen)])
    if result.directions_held is not None:
        td[schema.DIRECTIONS_HELD] = torch.as_tensor(result.directions_held, dtype=torch.int64)
        td[schema.WORST_DISPLACEMENT] = torch.as_tensor(result.worst_displacement, dtype=torch.float32)
    return td, report(chosen, result.held, infeasible)


def format_report(report: SynthesisReport) -> str:
    """Candidates, verified fraction, and the yield table (with what rejected each type without a grasp)."""
    lines = [f"physics verification: {report.n_verified}/{report.n_candidates} candidate grasps held "
             f"({100.0 * report.n_verified / max(1, report.n_candidates):.1f}%)"]
    if report.infeasible:
        lines.append(f"{len(report.infeasible)} grasp type x object x side combinations gave no candidate (no IK "
                     "solution within tolerance, or none that held; skipped, not forced): cand 0 below")
    lines.append(format_yields(report.cells, report.bounds))
    return "\n".join(lines)


def synthesis_metrics(report: SynthesisReport) -> dict:
    """The run's metrics: totals, the yield per grasp type and the tolerance factors of the hand."""
    return {"candidates": report.n_candidates, "verified": report.n_verified,
            "verified_fraction": report.n_verified / max(1, report.n_candidates),
            "yield": type_summary(report.cells),
            "tolerance_factors": {} if report.tolerances is None else report.tolerances.factors}


def dataset_manifest(hand: HandSpec, objects: ObjectSet, physics: PhysicsOptions, config: SynthesisConfig,
                     seed: int, report: SynthesisReport) -> dict:
    """Everything needed to know what a generated dataset is and to regenerate it."""
    from dataclasses import asdict

    return {
        "hand": hand.name,
        "joints": list(hand.joints),
        "actuator": hand.actuator,
        "grasp_types": hand.grasp_type_names,
        "seed": int(seed),
        "generator_version": GENERATOR_VERSION,
        "objects": [{"name": o.name, "shape": o.shape, "size": o.size, "size_label": o.size_label,
                     "mass": o.mass, "sides": list(o.sides)} for o in objects],
        "synthesis": asdict(config),
        "physics": asdict(physics),
        "candidates": report.n_candidates,
        "verified": report.n_verified,
        "infeasible_cells": [list(c) for c in report.infeasible],
        "tolerances": None if report.tolerances is None else report.tolerances.manifest(),
        "yield": yield_rows(report.cells),
        "yield_per_type": type_summary(report.cells),
        "synthetic": True,
    }


def synthesis_identity(hand: HandSpec, objects: ObjectSet, physics: PhysicsOptions, config: SynthesisConfig,
                       seed: int) -> dict:
    """What a synthesis run produces (the checkpoint folder's identity): equal identities, equal datasets."""
    manifest = dataset_manifest(hand, objects, physics, config, seed, SynthesisReport([], []))
    return {**{k: manifest[k] for k in ("hand", "joints", "actuator", "grasp_types", "seed", "generator_version", "objects",
                                        "synthesis", "physics")}, "hand_digest": hand.digest}
