"""Verification throughput and the six-direction disturbance pass rate on the bundled grasps.

Replays every verified bundled grasp (qpos = stored ``start_posture``, targets = ``posture``)
through :class:`GraspVerifier` three times: the gravity hold only, + six directions at each
object's own weight, + six directions at 1 N (a 100 g object's weight). Prints evaluations/s and
pass rates per grasp type. Run: ``python tests/benchmarks/verify_directions.py [n_grasps]``.
"""

import sys
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from conftest import load_conf  # noqa: E402

from tensorsyn.data import bundled_dataset_path, load_dataset, schema  # noqa: E402
from tensorsyn.data.verify import GraspVerifier, VerifyConfig  # noqa: E402

hand, objects, physics = load_conf("hand", "shadow"), load_conf("objects", "thesis"), load_conf("physics", "grasp")
td, manifest = load_dataset(bundled_dataset_path(hand.name), hand)
td = td[td[schema.VERIFIED]]
if len(sys.argv) > 1:  # an evenly spaced subset: every type and object
    td = td[np.linspace(0, len(td) - 1, int(sys.argv[1])).round().astype(int)]
names = [o["name"] for o in manifest["objects"]]
objs = [objects[names[int(i)]] for i in td[schema.OBJECT_ID]]
types = [manifest["grasp_types"][int(i)] for i in td[schema.GRASP_TYPE].argmax(-1)]
args = (objs, types, td[schema.START_POSTURE].double().numpy(), td[schema.POSTURE].double().numpy(),
        td[schema.POSITION].double().numpy(), td[schema.ROTATION].double().numpy())
print(f"{len(objs)} verified bundled grasps; masses (g): "
      + ", ".join(f"{o.name} {1000 * o.mass:.0f}" for o in objects))
runs = (("hold only", dict(disturb_time=0.0)), ("6 dirs, own weight", dict(disturb_time=2.0)),
        ("6 dirs, own weight 1 s", dict(disturb_time=1.0)), ("6 dirs, 1 N", dict(disturb_time=2.0, disturb_load=1.0)))
for label, extra in runs:
    with GraspVerifier(hand, physics, VerifyConfig(**extra)) as v:
        t = time.perf_counter()
        r = v.verify(*args)
        dt = time.perf_counter() - t
    line = f"{label:20s} {len(objs) / dt:6.1f} evaluations/s  held {r.held.mean():.1%}"
    if r.directions_held is not None:
        all6 = r.held
        by = defaultdict(list)
        for t_, ok in zip(types, all6):
            by[t_].append(ok)
        line += (f"  (= hold + all 6)  mean directions {r.directions_held.mean():.2f}  worst drift "
                 f"median {100 * np.median(r.worst_displacement):.1f} cm\n    per type: "
                 + ", ".join(f"{k} {np.mean(v_):.0%} ({len(v_)})" for k, v_ in sorted(by.items())))
    print(line, flush=True)
