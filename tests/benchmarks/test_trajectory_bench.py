"""Time to generate one 10-step regrasp trajectory per model, on one CPU thread (thesis Table 3.3).

Run with ``.venv/bin/python -m pytest --benchmark-only --benchmark-enable tests/benchmarks``.
Models are trained for a few epochs on 500 synthetic postures: the cost of a trajectory depends on
the architecture and (for the GP-LVM) the training-set size, not on how well the model is trained.
"""

from pathlib import Path

import pytest
import torch
from hydra.utils import instantiate
from omegaconf import OmegaConf

from tensorsyn.synergy import interpolate, joint_interpolation
from tensorsyn.synergy.synthetic import synthetic_grasps

CONF = Path(__file__).resolve().parents[2] / "conf"
HAND = instantiate(OmegaConf.load(CONF / "hand/shadow.yaml"))
THESIS_MS = {"joint": 0.35, "pca": 0.42, "ae": 3.87, "vae": 3.85, "cvae": 4.32,
             "bcgplvm_linear": 5.72, "bcgplvm_mlp": 5.59, "bcgplvm_rbf": 5.62}
FEW_EPOCHS = {"pca": {}, "bcgplvm": dict(epochs=2, pretrain_epochs=2)}


pytestmark = pytest.mark.usefixtures("one_thread")


@pytest.fixture(scope="module")
def data():
    return synthetic_grasps(HAND, 500)


@pytest.mark.parametrize("name", list(THESIS_MS))
def test_trajectory_time(benchmark, name, data):
    start, goal = data["posture"][0], data["posture"][1]
    benchmark.extra_info["thesis_ms"] = THESIS_MS[name]
    if name == "joint":
        trajectory = benchmark(joint_interpolation, start, goal)
    else:
        overrides = FEW_EPOCHS.get(name.split("_")[0], dict(epochs=2))
        cfg = OmegaConf.merge(OmegaConf.load(CONF / f"model/{name}.yaml"), overrides)
        model = instantiate(cfg, hand=HAND).fit(data, seed=0, progress=False)
        condition = model.condition_of(data)
        c0, c1 = (None, None) if condition is None else (condition[0], condition[1])
        trajectory = benchmark(interpolate, model, start, goal, c0, c1)
    assert trajectory.shape == (10, HAND.n_joints)
