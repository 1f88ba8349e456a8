"""Where a trained chapter-5 sampler puts the object relative to its own posture (no physics).

For each sampled grasp the opposition heuristic is asked where the object should be for the sampled
posture and the requested side (``OppositionHeuristic.place`` with that axis): the faces where the
posture's opposition points meet the side on its closing path, the side's axis along the opposition.
Printed per grasp type, medians: the distance of the sampled object position from that point (mm),
and the angle between the requested side's axis, turned by the sampled rotation, and the posture's
opposition axis (deg, boxes and cylinders; 0 = aligned, a random rotation gives about 60). The same two numbers on the
generated held grasps the sampler was trained on are the reference (0 mm and 0 deg by construction,
up to joint-limit clipping). Run:
``python tests/benchmarks/sampler_alignment.py <sampler run dir> <its generated dataset dir> [per cell, default 24]``
(the dataset dir is the ``generated data:`` line of the run's ``sampler.log``).
"""

import sys
from pathlib import Path

import numpy as np
import torch
from hydra.utils import instantiate
from omegaconf import OmegaConf

from tensorsyn.data import load_dataset, schema
from tensorsyn.rotations import quat_rotate
from tensorsyn.sampling import load_sampler
from tensorsyn.sampling.heuristic import OppositionHeuristic
from tensorsyn.sampling.keys import OBJECT_AXIS

run_dir, data_dir = Path(sys.argv[1]), Path(sys.argv[2])
per_cell = int(sys.argv[3]) if len(sys.argv) > 3 else 24
torch.set_num_threads(1)
cfg = OmegaConf.load(run_dir / ".hydra" / "config.yaml")
hand, objects = instantiate(cfg.hand), instantiate(cfg.objects)
sampler = load_sampler(run_dir, hand)
heuristic = OppositionHeuristic(hand, instantiate(cfg.generation.heuristic), open_fraction=cfg.generation.execution.open_fraction)
type_names = list(hand.grasp_type_names)


def misalignment(posture, position, rotation, types, objs, axis):
    """(mm, deg) per grasp: position offset from the heuristic's point, side axis vs opposition axis."""
    place = heuristic.place(posture.double(), types, objs, torch.Generator().manual_seed(0), axis=axis)
    offset = 1000 * (position.double() - place.position).norm(dim=-1)
    opp = place.opposition[:, 1] - place.opposition[:, 0]
    u = opp / opp.norm(dim=-1, keepdim=True).clamp(min=1e-9)
    q = rotation.double() / rotation.double().norm(dim=-1, keepdim=True)
    side = quat_rotate(q, torch.nn.functional.one_hot(axis, 3).double())
    angle = np.degrees(np.arccos((side * u).sum(-1).abs().clamp(max=1.0).numpy()))
    angle[[o.shape == "sphere" for o in objs]] = np.nan  # a ball's rotation does not matter
    return offset.numpy(), angle, np.array(types)


# sampled: every trained object x type, its sides in turn (as the physics evaluation asks them)
rows = [(o, t, k % 3) for o in sampler.info["objects"] for t in sampler.info["grasp_types"] for k in range(per_cell)]
axis = torch.tensor([k for *_, k in rows])
cond = sampler.condition([t for _, t, _ in rows], [o for o, _, _ in rows], torch.tensor([objects[o].width(k) for o, _, k in rows]))
grasps = sampler.sample(cond, torch.Generator().manual_seed(0))
sampled = misalignment(grasps[schema.POSTURE], grasps[schema.POSITION], grasps[schema.ROTATION],
                       [t for _, t, _ in rows], [objects[o] for o, _, _ in rows], axis)
# reference: the held generated grasps (a seeded subset as large as the sampled set)
td, manifest = load_dataset(data_dir, hand)
held = td[td[schema.VERIFIED]]
held = held[torch.randperm(len(held), generator=torch.Generator().manual_seed(0))[:len(rows)]]
data = misalignment(held[schema.POSTURE], held[schema.POSITION], held[schema.ROTATION],
                    [type_names[i] for i in held[schema.GRASP_TYPE].argmax(-1).tolist()],
                    [objects[manifest["objects"][i]] for i in held[schema.OBJECT_ID].tolist()], held[OBJECT_AXIS])

iqr = lambda x: f"{np.nanmedian(x):5.1f} [{np.nanpercentile(x, 25):5.1f}, {np.nanpercentile(x, 75):5.1f}]"
print(f"{run_dir}: {len(rows)} sampled grasps ({per_cell} per object x type) and {len(held)} held generated ones;"
      " medians [p25, p75]")
print(f"| grasp type | sampled offset (mm) | sampled axis (deg) | data offset (mm) | data axis (deg) |\n|---|---|---|---|---|")
for t in [*sampler.info["grasp_types"], None]:
    m, d = (sampled[2] == t, data[2] == t) if t else (slice(None), slice(None))
    print(f"| {t or 'all'} | {iqr(sampled[0][m])} | {iqr(sampled[1][m])} | {iqr(data[0][d])} | {iqr(data[1][d])} |")
