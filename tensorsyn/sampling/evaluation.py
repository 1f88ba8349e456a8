"""Success rates of sampled grasps in physics (thesis 5.2.3) and of the heuristic baseline.

For every object and grasp type the sampler is asked for ``per_cell`` grasps, cycling over the
object's canonical side widths as the side size s to grasp (test-time conditioning of 5.2.2); each
grasp is executed with the same close / shake / hold test that generated the data. The heuristic
baseline is the success rate of the generation run itself (prior posture + opposition heuristic).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import torch
from tensordict import TensorDictBase

from tensorsyn.data import schema
from tensorsyn.objects import ObjectSet
from tensorsyn.sampling.execution import GraspExecutor
from tensorsyn.sampling.sampler import GraspSampler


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
    """The generation data's success rates: every row is one heuristic candidate executed in physics."""
    names = [manifest["objects"][i] for i in td[schema.OBJECT_ID].tolist()]
    types = schema.decode(td[schema.GRASP_TYPE], manifest["grasp_types"])
    return success_table(td[schema.VERIFIED].numpy(), names, objects, types)


def trained_sides(train: TensorDictBase, object_names: Sequence[str], grasp_types: Sequence[str]) -> set:
    """(object, grasp type, side width in mm) of every held training grasp: the sides each cell's data covers."""
    types = schema.decode(train[schema.GRASP_TYPE], list(grasp_types))
    return {(object_names[int(o)], t, round(1000 * float(s))) for o, t, s in
            zip(train[schema.OBJECT_ID].tolist(), types, train[schema.SIDE_SIZE].tolist())}


def evaluate_sampler(sampler: GraspSampler, executor: GraspExecutor, objects: ObjectSet, per_cell: int,
                     seed: int, grasp_types: Sequence[str] | None = None,
                     covered: set | None = None) -> tuple[dict, TensorDictBase]:
    """Sample ``per_cell`` grasps per trained object and grasp type, execute them, tabulate success.

    ``covered`` (:func:`trained_sides`): the table also gets ``covered_sides``, the success on the
    requested sides that the training data holds grasps of for that object and type (the others ask
    the sampler for a side its data never had, e.g. a 2 cm side in a palmar pinch), and
    ``covered_share``, the fraction of requests that were such sides."""
    types = list(grasp_types or sampler.info["grasp_types"])
    rows = [(o, t, objects[o].width(k % 3)) for o in sampler.info["objects"] for t in types for k in range(per_cell)]
    cond = sampler.condition([r[1] for r in rows], [r[0] for r in rows], torch.tensor([r[2] for r in rows]))
    grasps = sampler.sample(cond, torch.Generator().manual_seed(seed))
    rotation = grasps[schema.ROTATION].double()
    result = executor.execute([objects[r[0]] for r in rows], grasps[schema.POSTURE].double().numpy(),
                              grasps[schema.POSITION].double().numpy(),
                              (rotation / rotation.norm(dim=-1, keepdim=True)).numpy())
    grasps.set(schema.VERIFIED, torch.as_tensor(result.held))
    table = success_table(result.held, [r[0] for r in rows], objects, [r[1] for r in rows])
    if covered is not None:
        mask = np.array([(o, t, round(1000 * s)) in covered for o, t, s in rows])
        table["covered_share"] = float(mask.mean())
        table["covered_sides"] = success_table(result.held[mask], [r[0] for r, m in zip(rows, mask) if m], objects,
                                               [r[1] for r, m in zip(rows, mask) if m]) if mask.any() else None
    return table, grasps
