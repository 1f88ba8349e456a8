"""Simulated 6-DoF grasp data at scale (thesis 5.1.1): prior postures, heuristic poses, physics.

1. An initial cVAE conditioned on grasp type only (trained on the small bundled dataset, then only
   used here) samples candidate postures for the chapter-5 grasp types.
2. :class:`~tensorsyn.sampling.heuristic.OppositionHeuristic` places each object between the
   posture's opposition segments, one canonical axis along the opposition axis.
3. :class:`~tensorsyn.sampling.execution.GraspExecutor` closes, shakes and holds; every evaluation
   is recorded with its outcome (``verified``), so the heuristic's success rate is the baseline.

Work is cut into shards (one object x grasp type x chunk, each with its own seed derived from the
run seed and the shard's name), so a Hydra multirun can split the shards over jobs
(``shard_index``/``num_shards``) and an interrupted run resumes: a shard file is written
atomically and only then listed in ``manifest.json`` (also atomic), and completed shards are never
recomputed. :func:`merge_shards` concatenates them into one schema dataset.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

import torch
from tensordict import TensorDict
from tqdm.auto import tqdm

from tensorsyn.data import schema
from tensorsyn.data.store import dataset_fingerprint, save_dataset
from tensorsyn.hands import HandKinematics, HandSpec
from tensorsyn.objects import ObjectSet, ObjectSpec
from tensorsyn.physics import PhysicsOptions
from tensorsyn.runs import atomic_write, atomic_write_text
from tensorsyn.sampling.execution import ExecutionConfig, GraspExecutor
from tensorsyn.sampling.keys import OBJECT_AXIS, OBJECT_TYPE
from tensorsyn.sampling.heuristic import CHAPTER5_TYPES, OppositionHeuristic, check_grasp_types, side_width
from tensorsyn.synergy import CVAE

MANIFEST = "manifest.json"
SHARDS = "shards"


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
    execution: ExecutionConfig = field(default_factory=ExecutionConfig)

    def __post_init__(self) -> None:
        if not isinstance(self.prior, PriorConfig):
            self.prior = PriorConfig(**dict(self.prior))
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


def train_prior(hand: HandSpec, dataset: TensorDict, grasp_types: list[str], config: PriorConfig, seed: int,
                progress: bool = False) -> tuple[CVAE, list[str]]:
    """The posture prior on the dataset's verified grasps; returns it and the types it can sample.

    A requested type without any training grasp cannot be sampled (its one-hot was never seen): it
    is dropped with a warning rather than decoded into arbitrary postures.
    """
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
                         generator: torch.Generator):
    """n candidate grasps of one type: prior postures and their heuristic object poses."""
    posture = sample_prior(prior, heuristic.hand.grasp_type_names, grasp_type, n, generator)
    return posture, heuristic.place(posture, [grasp_type] * n, generator)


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
        schema.SIDE_SIZE: torch.tensor([side_width(o, int(a)) for o, a in zip(objects, axis)], dtype=torch.float32),
        schema.GRASP_SIZE: fk.grasp_size(hand.apply_coupling(posture.double())).float(),
        schema.OBJECT_GRASP_SIZE: torch.as_tensor(result.object_grasp_size).float(),
        schema.POSITION: position.float(),
        schema.ROTATION: rotation.float(),
        schema.OBJECT_ID: oid,
        OBJECT_TYPE: torch.nn.functional.one_hot(oid, len(all_objects)).float(),
        OBJECT_AXIS: axis.long(),
        schema.VERIFIED: torch.as_tensor(result.held),
    }, batch_size=[n])


class ShardStore:
    """Shard files in ``out_dir/shards`` plus ``manifest.json`` (the run's identity).

    A shard is written to a temporary file and renamed into place, so a shard file that exists is
    complete; "done" is simply the set of shard files. That needs no shared mutable index, so jobs
    of a multirun writing shards into the same folder at the same time cannot lose each other's work.
    """

    def __init__(self, out_dir: str | Path, run_info: dict | None = None):
        self.dir = Path(out_dir)
        path = self.dir / MANIFEST
        if run_info is None:
            if not path.is_file():
                raise FileNotFoundError(f"{self.dir}: no {MANIFEST}; not a graspgen output folder")
            self.info = json.loads(path.read_text())["run"]
            return
        self.info = run_info
        if path.is_file():
            stored = json.loads(path.read_text())["run"]
            if stored != run_info:
                raise ValueError(f"{path}: written by a different generation config {stored} "
                                 f"(this run: {run_info}); use a fresh out_dir")
        else:
            (self.dir / SHARDS).mkdir(parents=True, exist_ok=True)
            atomic_write_text(path, json.dumps({"run": run_info}, indent=2, sort_keys=True))

    def done(self) -> list[str]:
        return sorted(p.stem for p in (self.dir / SHARDS).glob("*.pt"))

    def path(self, name: str) -> Path:
        return self.dir / SHARDS / f"{name}.pt"

    def write(self, shard: Shard, td: TensorDict) -> None:
        buf = io.BytesIO()
        torch.save(td.to_dict(), buf)
        atomic_write(self.path(shard.name), lambda f: f.write(buf.getvalue()))

    def load(self, name: str) -> TensorDict:
        data = torch.load(self.path(name), weights_only=True)
        return TensorDict(data, batch_size=[len(data[schema.POSTURE])])


def generate(hand: HandSpec, objects: ObjectSet, physics: PhysicsOptions, config: GenerationConfig,
             prior_data: TensorDict, out_dir: str | Path, seed: int, *, shard_index: int = 0, num_shards: int = 1,
             progress: bool = True, on_shard: Callable[[Shard], None] | None = None) -> dict:
    """Run this job's share of the shards that are not done yet; returns timing and counts."""
    types = check_grasp_types(hand, config.grasp_types)
    chosen = [objects[n] for n in config.objects] if config.objects else objects.dataset_objects()
    names = [o.name for o in chosen]
    info = {"seed": int(seed), "objects": names, "grasp_types": types, "per_cell": config.per_cell,
            "shard_size": config.shard_size, "prior": _plain(dataclasses.asdict(config.prior)),
            "execution": _plain(dataclasses.asdict(config.execution)), "physics": _plain(dataclasses.asdict(physics)),
            "prior_data": dataset_fingerprint(prior_data)}  # a changed prior dataset must not resume old shards
    store = ShardStore(out_dir, info)
    torch.set_num_threads(1)
    prior, usable = train_prior(hand, prior_data, types, config.prior, seed)
    plan = plan_shards(chosen, usable, config.per_cell, config.shard_size)
    mine = [s for k, s in enumerate(plan) if k % num_shards == shard_index]
    done = set(store.done())
    todo = [s for s in mine if s.name not in done]
    heuristic = OppositionHeuristic(hand)
    stats = {"shards_total": len(plan), "shards_this_job": len(mine), "shards_skipped": len(mine) - len(todo),
             "evaluations": 0, "sim_seconds": 0.0, "skipped_types": [t for t in types if t not in usable]}
    with GraspExecutor(hand, physics, config.execution) as executor:
        for shard in tqdm(todo, desc="graspgen shards", disable=not progress):
            gen = torch.Generator().manual_seed(shard.seed(seed))
            obj = objects[shard.obj]
            posture, place = heuristic_candidates(prior, heuristic, shard.grasp_type, shard.size, gen)
            kinds = [shard.grasp_type] * shard.size
            start = time.perf_counter()
            result = executor.execute([obj] * shard.size, posture.numpy(), place.position.numpy(), place.rotation.numpy())
            seconds = time.perf_counter() - start
            td = grasp_record(hand, heuristic.fk, [obj] * shard.size, names, kinds, posture, place.position,
                              place.rotation, place.axis, result)
            store.write(shard, td)
            stats["evaluations"] += shard.size
            stats["sim_seconds"] += seconds
            if on_shard is not None:
                on_shard(shard)
    stats["evals_per_second"] = stats["evaluations"] / max(stats["sim_seconds"], 1e-9)
    return stats


def _plain(value):
    """JSON-comparable copy (tuples and config lists as lists), so a stored run info compares equal."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)) or hasattr(value, "__iter__") and not isinstance(value, str):
        return [_plain(v) for v in value]
    return value


def merge_shards(hand: HandSpec, out_dir: str | Path, dataset_dir: str | Path) -> tuple[Path, dict]:
    """Concatenate every completed shard (sorted by name) into one schema dataset at ``dataset_dir``."""
    store = ShardStore(out_dir)
    names = store.done()
    if not names:
        raise RuntimeError(f"{out_dir}: no completed shards to merge")
    td = torch.cat([store.load(n) for n in names])
    manifest = {"hand": hand.name, "joints": list(hand.joints), "grasp_types": hand.grasp_type_names, "seed": store.info["seed"],
                "generator_version": "graspgen-1", "objects": store.info["objects"],
                "generation": store.info, "shards": len(names)}
    return save_dataset(td, dataset_dir, manifest), manifest
