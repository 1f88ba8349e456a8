"""Why heuristic candidates fail, per grasp type: measured in the generation's own physics.

Draws the generation's candidates (posture prior + opposition heuristic, conf/generation/chapter5.yaml)
for every dataset object and sampleable grasp type, executes them with the generation's executor and
prints per type: the success rate; the opposition distance of the posture (the closed target) and of
the partly opened start against the object's width along the opposition axis; the deepest hand-object
overlap at the start state; which digits touch the object at the end of the close; when the object
drops. Run: ``python tests/benchmarks/heuristic_diagnosis.py [per_cell]`` (default 12: 540 grasps).
"""

import sys
import zlib
from pathlib import Path

import numpy as np
import torch
from hydra.utils import instantiate
from omegaconf import OmegaConf

from tensorsyn.data import bundled_dataset_path, load_dataset
from tensorsyn.sampling.execution import GraspExecutor
from tensorsyn.sampling.generation import heuristic_candidates, train_prior
from tensorsyn.sampling.heuristic import OppositionHeuristic

CONF = Path(__file__).resolve().parents[2] / "conf"
per_cell = int(sys.argv[1]) if len(sys.argv) > 1 else 12
torch.set_num_threads(1)
load = lambda group, name: instantiate(OmegaConf.load(CONF / group / f"{name}.yaml"))
hand, objects, physics = load("hand", "shadow"), load("objects", "thesis"), load("physics", "grasp")
config = instantiate(OmegaConf.load(CONF / "generation/chapter5.yaml"), per_cell=per_cell, shard_size=per_cell)
config.execution.nthread = 1
prior, types = train_prior(hand, load_dataset(bundled_dataset_path(hand.name), hand)[0], config.grasp_types,
                           config.prior, seed=0)
heuristic = OppositionHeuristic(hand, config.heuristic, open_fraction=config.execution.open_fraction)
rows, drawn = [], 0  # (type, object, posture, placement)
ex = GraspExecutor(hand, physics, config.execution)
for obj in objects.dataset_objects():
    for t in types:
        g = torch.Generator().manual_seed(zlib.crc32(f"{obj.name}/{t}".encode()))
        place, n, _ = heuristic_candidates(prior, heuristic, t, per_cell, g, obj, ex)
        rows.append((t, obj, place.posture, place))
        drawn += n
objs = [o for t, o, q, p in rows for _ in range(len(q))]
gtype = np.array([t for t, o, q, p in rows for _ in range(len(q))])
posture = torch.cat([q for *_, q, p in rows])
place = [p for *_, p in rows]
position, rotation = torch.cat([p.position for p in place]), torch.cat([p.rotation for p in place])
axis = torch.cat([p.axis for p in place])
width = np.array([o.width(int(a)) for o, a in zip(objs, axis)])
opp = heuristic.opposition_points(posture, list(gtype))
aperture = (opp[:, 1] - opp[:, 0]).norm(dim=-1).numpy()
opp_start = heuristic.opposition_points((1 - config.execution.open_fraction) * posture, list(gtype))
aperture_start = (opp_start[:, 1] - opp_start[:, 0]).norm(dim=-1).numpy()
with ex:
    r = ex.execute(objs, posture.numpy(), position.numpy(), rotation.numpy())
digits = list(hand.digits) + ["palm"]
cm = lambda x: f"{100 * np.median(x):5.1f}"
pc = lambda m: f"{100 * np.mean(m):4.0f}%"
fits = torch.cat([p.fits for p in place]).numpy()
print(f"{len(objs)} candidates from {drawn} prior postures, {per_cell} per object x type; "
      f"{pc(fits)} fit their object; success {pc(r.held)}")
print("type               held | aperture start width (median cm) | w>start pen>2mm pen med(mm) |"
      " touch at close: " + " ".join(digits) + " th&ff | drop <1s later")
for t in dict.fromkeys(gtype):
    m = gtype == t
    touch = r.close_digits[m]
    both = touch[:, digits.index("th")] & touch[:, digits.index("ff")]
    dropped = np.isfinite(r.drop_time[m])
    print(f"{t:18s} {pc(r.held[m])} | {cm(aperture[m])} {cm(aperture_start[m])} {cm(width[m])} |"
          f" {pc(width[m] > aperture_start[m])} {pc(r.start_penetration[m] > 0.002)} {1000 * np.median(r.start_penetration[m]):6.1f} |"
          f" " + " ".join(pc(touch[:, k]) for k in range(len(digits))) + f" {pc(both)} |"
          f" {pc(r.drop_time[m] <= 1.0)} {pc(dropped & (r.drop_time[m] > 1.0))}")
held_fail = ~r.held & ~np.isfinite(r.drop_time)
print(f"failed without drifting past max_drift (lost contact at the end): {pc(held_fail)}")
