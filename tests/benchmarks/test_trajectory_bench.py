"""Time to generate one 10-step regrasp trajectory per model, on one CPU thread (thesis Table 3.3),
and the call counts that keep it fast (one encode, one decode per trajectory).

Run with ``.venv/bin/python -m pytest --benchmark-only --benchmark-enable tests/benchmarks``.
Models are trained for a few epochs on 500 synthetic postures: the cost of a trajectory depends on
the architecture and (for the GP-LVM) the training-set size, not on how well the model is trained.
"""

from pathlib import Path

import pytest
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


@pytest.mark.parametrize("anchor", ["none", "start", "both"])
def test_a_trajectory_is_one_encode_and_one_decode(anchor, data, monkeypatch):
    """The default D(z) and the anchored variants decode the latent path once: an anchor's residual
    reuses the path's end decoded with that end's condition (anchor=start decoding the ends again
    was what made trajectories 1.5-2x slower); only a decode-condition offset costs one more decode."""
    from tensorsyn.synergy import CVAE

    model = CVAE(HAND, 2, epochs=1).fit(data, seed=0, progress=False)
    calls = {"encode": 0, "decode": 0}
    for name in calls:
        original = getattr(model, name)
        monkeypatch.setattr(model, name, lambda *a, _f=original, _n=name, **k: calls.__setitem__(_n, calls[_n] + 1) or _f(*a, **k))
    c = model.condition_of(data)
    interpolate(model, data["posture"][0], data["posture"][1], c[0], c[0], anchor=anchor)
    assert calls == {"encode": 1, "decode": 1}
    calls.update(encode=0, decode=0)
    interpolate(model, data["posture"][0], data["posture"][1], c[0], c[0], condition=c[0] * 0.5, anchor=anchor)
    assert calls == {"encode": 1, "decode": {"none": 1, "start": 2, "both": 3}[anchor]}
