"""How far the bundled grasps' end postures move under floating-point-level differences.

MuJoCo's arithmetic differs in the last bits between CPUs (instruction sets, compiler paths), and a
contact-rich 4-16 s rollout amplifies such bits. This replays every bundled grasp as
``tests/test_bundled_replay.py`` does, once as stored and ``repeats`` times with the start posture
moved by ``eps`` rad (a seeded +-eps per joint: a last-bits difference of the start state), then once
with gravity scaled by 1 + ``eps`` (a last-bits difference in every step, as another CPU's arithmetic
makes), and prints
the verdicts that change and the spread of the end postures against the stored ``contact_posture``.
The replay test's posture tolerance is set from this measurement (``docs/simulation.md``).
Run: ``python tests/benchmarks/replay_spread.py [eps] [repeats]``.
"""

import dataclasses
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from conftest import load_conf  # noqa: E402

from tensorsyn.data import bundled_dataset_path, load_dataset, schema  # noqa: E402
from tensorsyn.data.verify import GraspVerifier, VerifyConfig  # noqa: E402

eps = float(sys.argv[1]) if len(sys.argv) > 1 else 1e-9
repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 2
hand, objects, physics = load_conf("hand", "shadow"), load_conf("objects", "thesis"), load_conf("physics", "grasp")
td, manifest = load_dataset(bundled_dataset_path(hand.name), hand)
names = [o["name"] for o in manifest["objects"]]
objs = [objects[names[int(i)]] for i in td[schema.OBJECT_ID]]
types = schema.decode(td[schema.GRASP_TYPE], manifest["grasp_types"])
start = td[schema.START_POSTURE].double().numpy()
rest = (td[schema.POSTURE].double().numpy(), td[schema.POSITION].double().numpy(), td[schema.ROTATION].double().numpy())
stored = td[schema.CONTACT_POSTURE].double().numpy()
rng = np.random.default_rng(0)


def replay(physics, start, label):
    with GraspVerifier(hand, physics, VerifyConfig(**manifest["synthesis"]["verify"])) as verifier:
        r = verifier.verify(objs, types, start, *rest)
    diff = np.abs(r.measured_posture - stored)
    flips = int((r.held != td[schema.VERIFIED].numpy()).sum())
    dirs = int((r.directions_held != td[schema.DIRECTIONS_HELD].numpy()).sum())
    print(f"{label}: verdicts changed {flips}/{len(objs)}, directions changed {dirs}; end-posture |diff| "
          f"max {diff.max():.2e} rad, p99.9 {np.quantile(diff, 0.999):.2e}, angles > 1e-4 rad: "
          f"{int((diff > 1e-4).sum())}/{diff.size} in {int((diff > 1e-4).any(1).sum())} grasps", flush=True)


for k in range(repeats + 1):
    replay(physics, start if k == 0 else start + eps * rng.choice([-1.0, 1.0], size=start.shape),
           "as stored" if k == 0 else f"start +-{eps:g} rad #{k}")
replay(dataclasses.replace(physics, gravity=[g * (1 + eps) for g in physics.gravity]), start, f"gravity x (1 + {eps:g})")
