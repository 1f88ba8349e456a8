"""Simulated 6-DoF grasp data at scale (thesis 5.1.1): prior postures, heuristic poses, physics.

1. An initial cVAE conditioned on grasp type only (trained on the small bundled dataset, then only
   used here) samples candidate postures for the chapter-5 grasp types.
2. :class:`~tensorsyn.sampling.heuristic.OppositionHeuristic` places each object between the
   posture's opposition segments, one canonical axis along the opposition axis, its faces where the
   segments meet it on the posture's closing path; the commanded posture closes on past contact
   (postures no side of the object fits, or whose open start overlaps the object in the physics
   scene, are redrawn).
3. :class:`~tensorsyn.sampling.execution.GraspExecutor` closes, shakes and holds; every evaluation
   is recorded with its outcome (``verified``), so the heuristic's success rate is the baseline.

Work is cut into shards (one object x grasp type x chunk, each with its own seed derived from the
run seed and the shard's name), so a Hydra multirun can split the shards over jobs
(``shard_index``/``num_shards``) and an interrupted run resumes (:class:`tensorsyn.data.shards.ShardDir`:
a shard counts as done only if it matches the checksum in ``manifest.json``; a damaged one is named
and regenerated). :func:`merge_shards` concatenates them into one schema dataset, all planned
shards or nothing. :func:`generation_dir` is the folder rule graspgen and the sampler share.
"""

from __future__ import annotations

import dataclasses
import hashlib
import logging
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

import torch
from tensordict import TensorDict
from tqdm.auto import tqdm

from tensorsyn.data import schema
from tensorsyn.data.shards import ShardDir, identity_dir, run_identity
from tensorsyn.data.store import DatasetError, dataset_fingerprint, save_dataset
from tensorsyn.hands import HandKinematics, HandSpec
from tensorsyn.objects import ObjectSet, ObjectSpec
from tensorsyn.physics import PhysicsOptions
from tensorsyn.sampling.execution import ExecutionConfig, GraspExecutor
from tensorsyn.sampling.keys import OBJECT_AXIS, OBJECT_TYPE
from tensorsyn.sampling.heuristic import CHAPTER5_TYPES, HeuristicConfig, OppositionHeuristic, Placement, check_grasp_types
from tensorsyn.synergy import CVAE

log = logging.getLogger(__name__)



@dataclass
class PriorConfig:
    """The initial cVAE (posture | grasp type)."""

    latent_dim: int = 3
    hidden: Sequence[int] = (64, 64)
    epochs: int = 300
    batch_size: int = 64
    lr: float = 1e-3
    kl_weight: float = 0.05


@dataclass
class GenerationConfig:
    grasp_types: Sequence[str] = CHAPTER5_TYPES
    objects: Sequence[str] | None = None   # null = the object set's dataset objects (3 boxes, cylinders, spheres)
    per_cell: int = 40                     # evaluations per object and grasp type (paper: 5000)
    shard_size: int = 40
    prior: PriorConfig = field(default_factory=PriorConfig)
    heuristic: HeuristicConfig = field(default_factory=HeuristicConfig)
    execution: ExecutionConfig = field(default_factory=ExecutionConfig)

    def __post_init__(self) -> None:
        if not isinstance(self.prior, PriorConfig):
            self.prior = PriorConfig(**dict(self.prior))
        if not isinstance(self.heuristic, HeuristicConfig):
            self.heuristic = HeuristicConfig(**dict(self.heuristic))
        if not isinstance(self.execution, ExecutionConfig):
            self.execution = ExecutionConfig(**dict(self.execution))
        self.grasp_types = [str(t) for t in self.grasp_types]
        self.objects = None if self.objects is None else [str(o) for o in self.objects]
        if self.per_cell < 1 or self.shard_size < 1:
            raise ValueError(f"generation: per_cell={self.per_cell} and shard_size={self.shard_size} must be >= 1")


@dataclass(frozen=True)
class Shard:
    obj: str
    grasp_type: str
    index: int
    size: int

    @property
    def name(self) -> str:
        return f"{self.obj}__{self.grasp_type}__{self.index:05d}"

    def seed(self, run_seed: int) -> int:
        return int.from_bytes(hashlib.sha256(f"{run_seed}/{self.name}".encode()).digest()[:4], "little")


def plan_shards(objects: list[ObjectSpec], grasp_types: list[str], per_cell: int, shard_size: int) -> list[Shard]:
    out = []
    for o in objects:
        for t in grasp_types:
            for k, start in enumerate(range(0, per_cell, shard_size)):
                out.append(Shard(o.name, t, k, min(shard_size, per_cell - start)))
    return out


def prior_types(hand: HandSpec, dataset: TensorDict, grasp_types: list[str]) -> list[str]:
    """The types of ``grasp_types`` the prior can sample: those with verified grasps in ``dataset``.

    A requested type without any training grasp cannot be sampled (its one-hot was never seen): it
    is dropped with a warning rather than decoded into arbitrary postures."""
    check_grasp_types(hand, grasp_types)
    if schema.VERIFIED in dataset.keys():
        dataset = dataset[dataset[schema.VERIFIED]]
    counts = dict(zip(hand.grasp_type_names, dataset[schema.GRASP_TYPE].sum(0).tolist()))
    usable = [t for t in grasp_types if counts[t] > 0]
    missing = [t for t in grasp_types if t not in usable]
    if missing:
        warnings.warn(f"the posture prior's dataset has no grasps of type {missing}; these are not generated")
    if not usable:
        raise ValueError(f"no training grasps for any of the grasp types {grasp_types}")
    return usable


def train_prior(hand: HandSpec, dataset: TensorDict, grasp_types: list[str], config: PriorConfig, seed: int,
                progress: bool = False) -> tuple[CVAE, list[str]]:
    """The posture prior on the dataset's verified grasps; returns it and the types it can sample
    (:func:`prior_types`)."""
    usable = prior_types(hand, dataset, grasp_types)
    if schema.VERIFIED in dataset.keys():
        dataset = dataset[dataset[schema.VERIFIED]]
    model = CVAE(hand, latent_dim=config.latent_dim, condition_keys=[schema.GRASP_TYPE], hidden=config.hidden,
                 epochs=config.epochs, batch_size=config.batch_size, lr=config.lr, kl_weight=config.kl_weight)
    model.fit(dataset, seed=seed, progress=progress)
    return model, usable


def sample_prior(prior: CVAE, grasp_types: list[str], grasp_type: str, n: int, generator: torch.Generator) -> torch.Tensor:
    """n postures of one grasp type (one-hot over ``grasp_types``, the hand's vocabulary): latent
    points from the prior N(0, I) through the decoder."""
    one_hot = schema.one_hot([grasp_type], grasp_types, "grasp types")
    z = torch.randn(n, prior.latent_dim, generator=generator)
    with torch.no_grad():
        return prior.decode(z, one_hot.expand(n, -1)).double()


def heuristic_candidates(prior: CVAE, heuristic: OppositionHeuristic, grasp_type: str, n: int,
                         generator: torch.Generator, obj: ObjectSpec,
                         executor: GraspExecutor) -> tuple[Placement, int, int]:
    """n candidate grasps of one type on ``obj``, how many prior postures were drawn for them and how
    many of those fit the object.

    A placement fits when the object's side fits the posture's closing path
    (:meth:`OppositionHeuristic.place`) and, checked in ``executor``'s scene, the hand overlaps the
    object by at most ``heuristic.cfg.max_overlap`` at the open start
    (:meth:`GraspExecutor.start_overlap`). Postures that do not fit are redrawn, in batches of n, at
    most ``heuristic.cfg.max_draws`` batches; if still short, the rest are filled with non-fitting
    ones (``fits`` False), so every shard has n."""
    kept, drawn, left = [], 0, []
    for _ in range(heuristic.cfg.max_draws):
        posture = sample_prior(prior, heuristic.hand.grasp_type_names, grasp_type, n, generator)
        place = heuristic.place(posture, [grasp_type] * n, [obj] * n, generator)
        clear = executor.start_overlap([obj] * n, place.posture.numpy(), place.position.numpy(),
                                       place.rotation.numpy()) <= heuristic.cfg.max_overlap
        place.fits &= torch.as_tensor(clear)
        drawn += n
        kept.append(_rows(place, place.fits))
        left.append(_rows(place, ~place.fits))
        if sum(len(p.axis) for p in kept) >= n:
            break
    rows = _cat(kept + left)
    return _rows(rows, torch.arange(n)), drawn, sum(len(p.axis) for p in kept)


def _rows(place: Placement, index) -> Placement:
    return Placement(*(getattr(place, f.name)[index] for f in dataclasses.fields(Placement)))


def _cat(places: list[Placement]) -> Placement:
    return Placement(*(torch.cat([getattr(p, f.name) for p in places]) for f in dataclasses.fields(Placement)))


def grasp_record(hand: HandSpec, fk: HandKinematics, objects: list[ObjectSpec], all_objects: list[str],
                 grasp_types: list[str], posture: torch.Tensor, position: torch.Tensor, rotation: torch.Tensor,
                 axis: torch.Tensor, result) -> TensorDict:
    """The schema fields of one batch of executed grasps (thesis 5.2.1's list, in SI units)."""
    n = len(objects)
    oid = torch.tensor([all_objects.index(o.name) for o in objects])
    return TensorDict({
        schema.POSTURE: posture.float(),
        schema.MEASURED_POSTURE: torch.as_tensor(result.measured_posture).float(),
        schema.GRASP_TYPE: schema.one_hot(grasp_types, hand.grasp_type_names),
        schema.OBJECT_SHAPE: torch.nn.functional.one_hot(torch.tensor([o.shape_index for o in objects]), len(schema.OBJECT_SHAPES)).float(),
        schema.OBJECT_SIZE: torch.tensor([o.size_value for o in objects], dtype=torch.float32),
        schema.SIDE_SIZE: torch.tensor([o.width(int(a)) for o, a in zip(objects, axis)], dtype=torch.float32),
        schema.GRASP_SIZE: fk.grasp_size(hand.apply_coupling(posture.double())).float(),
        schema.OBJECT_GRASP_SIZE: torch.as_tensor(result.object_grasp_size).float(),
        schema.POSITION: position.float(),
        schema.ROTATION: rotation.float(),
        schema.OBJECT_ID: oid,
        OBJECT_TYPE: torch.nn.functional.one_hot(oid, len(all_objects)).float(),
        OBJECT_AXIS: axis.long(),
        schema.VERIFIED: torch.as_tensor(result.held),
    }, batch_size=[n])


def generation_identity(hand: HandSpec, objects: ObjectSet, physics: PhysicsOptions, config: GenerationConfig,
                        prior_data: TensorDict, seed: int) -> dict:
    """What a generation run produces, as plain JSON: equal identities give identical shards. Thread
    counts are left out (they change speed, not results); the prior's data enters by fingerprint."""
    types = check_grasp_types(hand, config.grasp_types)
    chosen = [objects[n] for n in config.objects] if config.objects else objects.dataset_objects()
    usable = prior_types(hand, prior_data, types)
    return run_identity({
        "hand": hand.name, "seed": int(seed), "objects": [o.name for o in chosen], "grasp_types": types,
        "per_cell": config.per_cell, "shard_size": config.shard_size, "prior": dataclasses.asdict(config.prior),
        "heuristic": dataclasses.asdict(config.heuristic),
        "execution": dataclasses.asdict(config.execution), "physics": dataclasses.asdict(physics),
        "prior_data": dataset_fingerprint(prior_data),
        "shards": [s.name for s in plan_shards(chosen, usable, config.per_cell, config.shard_size)]})


def generation_dir(root: str | Path, identity: dict) -> Path:
    """The one folder rule shared by ``launchers/graspgen.py`` and ``launchers/sampler.py``: generated
    data lives in ``<root>/n<per_cell>_seed<seed>_<identity hash>``, so a sampler finds the data a
    graspgen run made with the same generation config (and no other)."""
    return identity_dir(root, identity, f"n{identity['per_cell']}_seed{identity['seed']}")


def _load_shard(store: ShardDir, name: str) -> TensorDict:
    data = store.load(name)
    return TensorDict(data, batch_size=[len(data[schema.POSTURE])])


def generate(hand: HandSpec, objects: ObjectSet, physics: PhysicsOptions, config: GenerationConfig,
             prior_data: TensorDict, out_dir: str | Path, seed: int, *, shard_index: int = 0, num_shards: int = 1,
             progress: bool = True, on_shard: Callable[[Shard], None] | None = None) -> dict:
    """Run this job's share of the shards that are not done (or are damaged); returns timing and counts.
    The posture prior is trained only when there is a shard to run."""
    info = generation_identity(hand, objects, physics, config, prior_data, seed)
    store = ShardDir(out_dir, info)
    torch.set_num_threads(1)
    types = info["grasp_types"]
    names = {o.name: o for o in objects}
    plan = plan_shards([names[n] for n in info["objects"]], prior_types(hand, prior_data, types),
                       config.per_cell, config.shard_size)
    mine = [s for k, s in enumerate(plan) if k % num_shards == shard_index]
    done = store.done([s.name for s in mine])
    todo = [s for s in mine if s.name not in done]
    stats = {"shards_total": len(plan), "shards_this_job": len(mine), "shards_skipped": len(mine) - len(todo),
             "evaluations": 0, "postures_drawn": 0, "postures_fitting": 0, "sim_seconds": 0.0, "skipped_types": [t for t in types if t not in {s.grasp_type for s in plan}]}
    if todo:
        prior, _ = train_prior(hand, prior_data, types, config.prior, seed)
        heuristic = OppositionHeuristic(hand, config.heuristic, open_fraction=config.execution.open_fraction)
        with GraspExecutor(hand, physics, config.execution) as executor:
            for shard in tqdm(todo, desc="graspgen shards", disable=not progress):
                gen = torch.Generator().manual_seed(shard.seed(seed))
                obj = objects[shard.obj]
                place, drawn, fitting = heuristic_candidates(prior, heuristic, shard.grasp_type, shard.size, gen, obj,
                                                             executor)
                posture = place.posture
                stats["postures_drawn"] += drawn
                stats["postures_fitting"] += fitting
                start = time.perf_counter()
                result = executor.execute([obj] * shard.size, posture.numpy(), place.position.numpy(), place.rotation.numpy())
                stats["sim_seconds"] += time.perf_counter() - start
                td = grasp_record(hand, heuristic.fk, [obj] * shard.size, info["objects"], [shard.grasp_type] * shard.size,
                                  posture, place.position, place.rotation, place.axis, result)
                store.write(shard.name, td.to_dict())
                stats["evaluations"] += shard.size
                if on_shard is not None:
                    on_shard(shard)
    stats["evals_per_second"] = stats["evaluations"] / max(stats["sim_seconds"], 1e-9)
    stats["postures_fitting_share"] = stats["postures_fitting"] / stats["postures_drawn"] if stats["postures_drawn"] else None
    return stats


def merge_shards(hand: HandSpec, out_dir: str | Path, dataset_dir: str | Path) -> tuple[Path, dict]:
    """Concatenate every completed shard (sorted by name) into one schema dataset at ``dataset_dir``."""
    store = ShardDir(out_dir)
    names = store.identity["shards"]
    recorded = store.checksums()
    problems = {n: p for n in names if (p := store.problem(n, recorded.get(n))) is not None}
    if problems:
        first = ", ".join(f"{store.path(n).name} ({p})" for n, p in list(problems.items())[:5])
        raise DatasetError(f"{out_dir}: {len(problems)} of {len(names)} shards are not complete: {first}"
                           f"{' ...' if len(problems) > 5 else ''}; rerun the generation with this out_dir to "
                           "(re)generate them (the merged dataset was not changed)")
    td = torch.cat([_load_shard(store, n) for n in names])
    manifest = {"hand": hand.name, "joints": list(hand.joints), "grasp_types": hand.grasp_type_names,
                "seed": store.identity["seed"], "generator_version": "graspgen-1", "objects": store.identity["objects"],
                "generation": {k: v for k, v in store.identity.items() if k != "shards"},
                "shards": {n: recorded[n]["sha256"] for n in names}}
    return save_dataset(td, dataset_dir, manifest), manifest


def generated_dataset(hand: HandSpec, objects: ObjectSet, physics: PhysicsOptions, config: GenerationConfig,
                      prior_data: TensorDict, seed: int, *, root: str | Path, data_dir: str | Path | None = None,
                      progress: bool = True) -> tuple[TensorDict, dict, Path]:
    """The merged generated dataset of this generation config (``data_dir``, or the folder
    :func:`generation_dir` gives below ``root``): loaded if a graspgen run made it, else generated
    (resumable) and merged first, saying so in the log. Returns (grasps, manifest, dataset dir)."""
    from tensorsyn.data import load_dataset

    identity = generation_identity(hand, objects, physics, config, prior_data, seed)
    folder = Path(data_dir) if data_dir else generation_dir(root, identity)
    if not (folder / "dataset" / "manifest.json").is_file():
        log.warning("no generated data for this generation config in %s: generating its %d shards first",
                    folder, len(identity["shards"]))
        generate(hand, objects, physics, config, prior_data, folder, seed, progress=progress)
        merge_shards(hand, folder, folder / "dataset")
    log.info("generated data: %s", folder / "dataset")
    td, manifest = load_dataset(folder / "dataset", hand)
    return td, manifest, folder / "dataset"
