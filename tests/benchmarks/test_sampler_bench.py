"""Time to sample 1000 complete grasps with the cascade (Model 3, vMF head) on one CPU thread.

Thesis 5.2.1: 0.05 s for 1000 grasps; the issue's target is 5 ms. The sampler is trained for a
few epochs on synthetic data: sampling cost depends on the architecture, not on the training.
"""

from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir
from hydra.utils import instantiate
from omegaconf import OmegaConf
from tensordict import TensorDict

from tensorsyn.data import schema
from tensorsyn.sampling.keys import OBJECT_TYPE

CONF = Path(__file__).resolve().parents[2] / "conf"
OBJECTS = [f"object_{k}" for k in range(9)]
TYPES = ["tripod", "palmar_pinch", "parallel_extension", "tip_pinch", "lateral_tripod"]
VOCABULARY = list(OmegaConf.load(CONF / "hand/shadow.yaml").grasp_types)  # the one-hot order

pytestmark = pytest.mark.usefixtures("one_thread")


def _data(n=512):
    g = torch.Generator().manual_seed(0)
    obj, kind = torch.randint(0, 9, (n,), generator=g), torch.randint(0, 5, (n,), generator=g)
    rot = torch.randn(n, 4, generator=g)
    side = 0.02 + 0.04 * torch.rand(n, generator=g)
    return TensorDict({
        schema.POSTURE: torch.randn(n, 24, generator=g), schema.POSITION: 0.02 * torch.randn(n, 3, generator=g),
        schema.ROTATION: rot / rot.norm(dim=-1, keepdim=True),
        schema.GRASP_TYPE: schema.one_hot([TYPES[k] for k in kind], VOCABULARY),
        OBJECT_TYPE: torch.nn.functional.one_hot(obj, 9).float(), schema.SIDE_SIZE: side,
        schema.GRASP_SIZE: side - 0.005, schema.OBJECT_GRASP_SIZE: side + 0.01}, batch_size=[n])


@pytest.mark.parametrize("head", ["vmf", "nn"])
def test_sample_1000_grasps(benchmark, head):
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose(config_name="sampler", overrides=["sampler=model3", f"sampler.rotation_head={head}", "sampler.epochs=2"])
    hand = instantiate(OmegaConf.load(CONF / "hand/shadow.yaml"))
    sampler = instantiate(cfg.sampler, hand=hand).fit(_data(), OBJECTS, TYPES, seed=0, progress=False)
    cond = sampler.condition("tripod", "object_3", 0.03, n=1000)
    g = torch.Generator().manual_seed(0)
    out = benchmark(sampler.sample, cond, g)
    benchmark.extra_info.update(thesis_ms=50.0, target_ms=5.0, ms=1000 * benchmark.stats.stats.min)
    assert out[schema.ROTATION].shape == (1000, 4)
