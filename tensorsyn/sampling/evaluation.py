"""Success rates of sampled grasps in physics (thesis 5.2.3) and of the heuristic, under one protocol.

Every method gets the same draws: for every object and grasp type ``per_cell`` requests, cycling over
the object's canonical sides (test-time conditioning of 5.2.2: the side size s to grasp; the
heuristic aligns that side's axis, :func:`eval_rows`). Every draw is executed with the same close /
shake / hold test that generated the data. A draw is *placeable* when the requested side fits the
posture's closing path and the open hand overlaps the object by at most ``max_overlap``
(:func:`placeable`, the generation's own placement check). The heuristic's score counts a draw it
cannot place as a failure (the thesis executed every candidate, 5.1.1); the generation, which makes
training data, keeps redrawing until a placement fits. Each table also carries the fit-filtered
variant, ``fit_filter``: the success among the placeable draws, for the heuristic and the samplers alike.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import time
from pathlib import Path
from typing import Sequence

import numpy as np
import torch
from tensordict import TensorDictBase

from tensorsyn.data import schema
from tensorsyn.data.shards import run_identity
from tensorsyn.data.store import dataset_fingerprint
from tensorsyn.objects import ObjectSet
from tensorsyn.sampling.execution import GraspExecutor
from tensorsyn.runs import atomic_write_text, read_json
from tensorsyn.sampling.generation import sample_prior, train_prior
from tensorsyn.sampling.heuristic import OppositionHeuristic
from tensorsyn.sampling.sampler import GraspSampler, check_offsets


def success_table(held: np.ndarray, object_names: Sequence[str], objects: ObjectSet, grasp_types: Sequence[str]) -> dict:
    """Success % per object, per object shape (sphere/box/cylinder), per grasp type and on average."""
    held = np.asarray(held, dtype=float)
    names, types = np.asarray(object_names), np.asarray(grasp_types)
    shapes = np.asarray([objects[n].shape for n in object_names])
    pct = lambda m: float(100 * held[m].mean()) if m.any() else float("nan")
    return {"average": pct(np.ones(len(held), bool)), "n": int(len(held)),
            "per_shape": {s: pct(shapes == s) for s in schema.OBJECT_SHAPES if (shapes == s).any()},
            "per_object": {o: pct(names == o) for o in dict.fromkeys(object_names)},
            "per_grasp_type": {t: pct(types == t) for t in dict.fromkeys(grasp_types)}}


def heuristic_baseline(td: TensorDictBase, manifest: dict, objects: ObjectSet) -> dict:
    """The generation data's success rates (executed candidates, after its redraw-until-fit): what
    the training data holds, not the heuristic's score (:func:`evaluate_heuristic`)."""
    names = [manifest["objects"][i] for i in td[schema.OBJECT_ID].tolist()]
    types = schema.decode(td[schema.GRASP_TYPE], manifest["grasp_types"])
    return success_table(td[schema.VERIFIED].numpy(), names, objects, types)


def eval_rows(object_names: Sequence[str], grasp_types: Sequence[str], per_cell: int) -> list[tuple[str, str, int]]:
    """(object, grasp type, canonical axis of the side to grasp) of every draw: ``per_cell`` per cell,
    cycling over the three sides."""
    return [(o, t, k % 3) for o in object_names for t in grasp_types for k in range(per_cell)]


def placeable(heuristic: OppositionHeuristic, executor: GraspExecutor, objects: ObjectSet, rows, posture: torch.Tensor,
              position: torch.Tensor, rotation: torch.Tensor) -> np.ndarray:
    """[B] bool: the requested side fits the posture's closing path (:meth:`OppositionHeuristic.place`)
    and the hand's open start overlaps the object at this pose by at most ``heuristic.cfg.max_overlap``."""
    objs = [objects[r[0]] for r in rows]
    axis = torch.tensor([r[2] for r in rows])
    fits = heuristic.place(posture.double(), [r[1] for r in rows], objs, torch.Generator(), axis=axis).fits.numpy()
    overlap = executor.start_overlap(objs, posture.double().numpy(), position.double().numpy(), rotation.double().numpy())
    return fits & (overlap <= heuristic.cfg.max_overlap)


def _scored(held: np.ndarray, ok: np.ndarray, rows, objects: ObjectSet, counted: np.ndarray) -> dict:
    """The table of ``counted`` successes over every draw, with the fit-filtered variant beside it."""
    names, types = [r[0] for r in rows], [r[1] for r in rows]
    table = success_table(counted, names, objects, types)
    table["fit_filter"] = {"placeable_share": float(ok.mean()) if len(ok) else float("nan"),
                           "success": success_table(held[ok], [n for n, m in zip(names, ok) if m], objects,
                                                    [t for t, m in zip(types, ok) if m]) if ok.any() else None}
    return table


def evaluate_heuristic(prior, heuristic: OppositionHeuristic, executor: GraspExecutor, objects: ObjectSet,
                       object_names: Sequence[str], grasp_types: Sequence[str], per_cell: int, seed: int) -> dict:
    """The heuristic on the draws of :func:`eval_rows`: one prior posture per draw, the requested side
    aligned, executed; a draw it cannot place (:func:`placeable`) is a failure. ``executed_held``: the
    physics' verdict on every draw, placeable or not."""
    rows = eval_rows(object_names, grasp_types, per_cell)
    gen = torch.Generator().manual_seed(seed)
    posture = torch.cat([sample_prior(prior, heuristic.hand.grasp_type_names, t, per_cell, gen)
                         for o in object_names for t in grasp_types]) if rows else torch.zeros(0, heuristic.hand.n_joints)
    objs = [objects[r[0]] for r in rows]
    place = heuristic.place(posture, [r[1] for r in rows], objs, gen, axis=torch.tensor([r[2] for r in rows]))
    overlap = executor.start_overlap(objs, place.posture.numpy(), place.position.numpy(), place.rotation.numpy())
    ok = place.fits.numpy() & (overlap <= heuristic.cfg.max_overlap)
    result = executor.execute(objs, place.posture.numpy(), place.position.numpy(), place.rotation.numpy())
    table = _scored(result.held, ok, rows, objects, result.held & ok)
    table["executed_held"] = float(100 * result.held.mean()) if len(rows) else float("nan")
    return table


def trained_sides(train: TensorDictBase, object_names: Sequence[str], grasp_types: Sequence[str]) -> set:
    """(object, grasp type, side width in mm) of every held training grasp: the sides each cell's data covers."""
    types = schema.decode(train[schema.GRASP_TYPE], list(grasp_types))
    return {(object_names[int(o)], t, round(1000 * float(s))) for o, t, s in
            zip(train[schema.OBJECT_ID].tolist(), types, train[schema.SIDE_SIZE].tolist())}


def evaluate_sampler(sampler: GraspSampler, executor: GraspExecutor, objects: ObjectSet, per_cell: int,
                     seed: int, heuristic: OppositionHeuristic, grasp_types: Sequence[str] | None = None,
                     covered: set | None = None) -> tuple[dict, TensorDictBase]:
    """Sample one grasp per draw of :func:`eval_rows` (conditioned on the requested side's width),
    execute every one, tabulate success (and, in ``fit_filter``, success among the placeable ones).

    ``covered`` (:func:`trained_sides`): the table also gets ``covered_sides``, the success on the
    requested sides that the training data holds grasps of for that object and type (the others ask
    the sampler for a side its data never had, e.g. a 2 cm side in a palmar pinch), and
    ``covered_share``, the fraction of requests that were such sides."""
    types = list(grasp_types or sampler.info["grasp_types"])
    rows = eval_rows(sampler.info["objects"], types, per_cell)
    sides = torch.tensor([objects[o].width(k) for o, _, k in rows])
    cond = sampler.condition([r[1] for r in rows], [r[0] for r in rows], sides)
    grasps = sampler.sample(cond, torch.Generator().manual_seed(seed))
    rotation = grasps[schema.ROTATION].double()
    rotation = rotation / rotation.norm(dim=-1, keepdim=True)
    result = executor.execute([objects[r[0]] for r in rows], grasps[schema.POSTURE].double().numpy(),
                              grasps[schema.POSITION].double().numpy(), rotation.numpy())
    grasps.set(schema.VERIFIED, torch.as_tensor(result.held))
    ok = placeable(heuristic, executor, objects, rows, grasps[schema.POSTURE], grasps[schema.POSITION], rotation)
    table = _scored(result.held, ok, rows, objects, result.held)
    if covered is not None:
        mask = np.array([(o, t, round(1000 * objects[o].width(k))) in covered for o, t, k in rows])
        table["covered_share"] = float(mask.mean())
        table["covered_sides"] = success_table(result.held[mask], [r[0] for r, m in zip(rows, mask) if m], objects,
                                               [r[1] for r, m in zip(rows, mask) if m]) if mask.any() else None
    return table, grasps


def evaluate_offset_rules(sampler: GraspSampler, executor: GraspExecutor, objects: ObjectSet, per_cell: int,
                          seed: int, heuristic: OppositionHeuristic, rules, covered: set | None = None) -> dict[str, dict]:
    """:func:`evaluate_sampler` on the same draws under each other test-time offset rule in ``rules``
    (those equal to the sampler's own are skipped); the sampler keeps its own rule afterwards."""
    own, tables = sampler.test_offsets, {}
    try:
        for rule in rules:
            sampler.test_offsets = check_offsets(rule)
            if sampler.test_offsets != own:
                tables[str(rule)] = evaluate_sampler(sampler, executor, objects, per_cell, seed, heuristic,
                                                     covered=covered)[0]
    finally:
        sampler.test_offsets = own
    return tables


def cached_heuristic(data_dir: Path, hand, prior_data: TensorDictBase, generation, heuristic: OppositionHeuristic,
                     executor: GraspExecutor, objects: ObjectSet, object_names: Sequence[str],
                     grasp_types: Sequence[str], per_cell: int, eval_seed: int, seed: int) -> dict:
    """:func:`evaluate_heuristic` with the posture prior (the heuristic's trained part) trained with the
    training ``seed``, so that it pairs with each sampler seed on the same draws (``eval_seed``); its
    table is kept in ``<data_dir>/heuristic_eval/`` (one file per draw set and seed), since every
    sampler of a seed on this data gets the same."""
    key = run_identity({"seed": int(seed), "eval_seed": int(eval_seed), "per_cell": int(per_cell), "objects": list(object_names),
           "grasp_types": list(grasp_types), "prior": dataclasses.asdict(generation.prior),
           "heuristic": dataclasses.asdict(heuristic.cfg), "execution": dataclasses.asdict(generation.execution),
           "prior_data": dataset_fingerprint(prior_data)})  # thread counts left out: they change speed only
    path = Path(data_dir) / "heuristic_eval" / f"{hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]}.json"
    if path.is_file():
        return read_json(path)["table"]
    prior, _ = train_prior(hand, prior_data, list(generation.grasp_types), generation.prior, seed)
    table = evaluate_heuristic(prior, heuristic, executor, objects, object_names, grasp_types, per_cell, eval_seed)
    atomic_write_text(path, json.dumps({"key": key, "table": table}, indent=1))
    return table


def trained_types(train: TensorDictBase, grasp_types: Sequence[str]) -> list[str]:
    """The grasp types (in vocabulary order) with at least one training grasp: what a sampler is fit on."""
    return [t for t, n in zip(grasp_types, train[schema.GRASP_TYPE].sum(0).tolist()) if n > 0]


def evaluate_against_heuristic(sampler: GraspSampler, hand, physics, objects: ObjectSet, generation,
                               generated: TensorDictBase, manifest: dict, data_dir: Path, prior_data: TensorDictBase,
                               *, per_cell: int, eval_seed: int, seed: int, also_offsets: Sequence) -> tuple[dict, list]:
    """Chapter 5's evaluation of a trained ``sampler``: its success on the draws of ``eval_seed``, the
    same draws under the ``also_offsets`` test-time rules, the heuristic paired with training ``seed`` on
    them, and the generated data's own heuristic rate; (metrics, the sampler's executed grasps)."""
    train = generated[generated[schema.VERIFIED]]
    heuristic = OppositionHeuristic(hand, generation.heuristic, open_fraction=generation.execution.open_fraction)
    with GraspExecutor(hand, physics, generation.execution) as executor:
        start = time.perf_counter()
        covered = trained_sides(train, manifest["objects"], manifest["grasp_types"])
        success, grasps = evaluate_sampler(sampler, executor, objects, per_cell, eval_seed, heuristic, covered=covered)
        also = evaluate_offset_rules(sampler, executor, objects, per_cell, eval_seed, heuristic, also_offsets,
                                     covered=covered)
        seconds = time.perf_counter() - start
        baseline = cached_heuristic(data_dir, hand, prior_data, generation, heuristic, executor, objects,
                                    manifest["objects"], trained_types(train, manifest["grasp_types"]), per_cell,
                                    eval_seed, seed)
    return {"eval_seconds": seconds, "heuristic": baseline, "success": success, "offset_variants": also,
            "generated_data": heuristic_baseline(generated, manifest, objects)}, grasps
