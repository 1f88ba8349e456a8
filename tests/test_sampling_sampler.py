"""The grasp sampler: every chapter-5 model is a config override; conditioning checks; TensorDict stages."""

import warnings
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir
from hydra.utils import instantiate
from omegaconf import OmegaConf
from tensordict import TensorDict

from tensorsyn.data import schema
from tensorsyn.sampling import GraspSampler, load_sampler
from tensorsyn.sampling.keys import OBJECT_TYPE

CONF = str(Path(__file__).resolve().parents[1] / "conf")
OBJECTS = ["ball_small", "box_medium"]
TYPES = ["tripod", "tip_pinch"]
VOCABULARY = list(OmegaConf.load(Path(CONF) / "hand/shadow.yaml").grasp_types)  # the one-hot order


def _compose(*overrides):
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        return compose(config_name="sampler", overrides=list(overrides))


def _data(n=256, seed=0):
    """Synthetic grasps whose rotation is a fixed quaternion per object (a learnable rule)."""
    g = torch.Generator().manual_seed(seed)
    obj = torch.randint(0, 2, (n,), generator=g)
    kind = torch.randint(0, 2, (n,), generator=g)
    side = torch.where(obj == 0, 0.03, 0.025) + 0.002 * torch.rand(n, generator=g)
    rot = torch.tensor([[1.0, 0.0, 0.0, 0.0], [0.0, 0.6, 0.0, 0.8]])[obj]
    return TensorDict({
        schema.POSTURE: 0.3 * torch.randn(n, 24, generator=g) + kind[:, None].float(),
        schema.POSITION: 0.01 * torch.randn(n, 3, generator=g) + torch.tensor([0.0, -0.05, 0.1]),
        schema.ROTATION: rot,
        schema.GRASP_TYPE: schema.one_hot([TYPES[k] for k in kind], VOCABULARY),
        OBJECT_TYPE: torch.nn.functional.one_hot(obj, 2).float(),
        # the data's own offsets differ per grasp type: tripod Gs = s - 0.5 cm, tip pinch s + 0.5 cm
        schema.SIDE_SIZE: side, schema.GRASP_SIZE: side - 0.005 + 0.01 * kind, schema.OBJECT_GRASP_SIZE: side + 0.01,
    }, batch_size=[n])


@pytest.mark.parametrize("name,stages", [("model1", 1), ("model2", 2), ("model3", 3), ("variant4", 3), ("variant7", 3)])
def test_models_are_config_overrides(shadow, name, stages):
    cfg = _compose(f"sampler={name}")
    s = instantiate(cfg.sampler, hand=shadow)
    assert len(s.stages) == stages
    produced = [t for st in s.stages.values() for t in st["targets"]]
    assert sorted(produced) == ["position", "posture", "rotation"]
    if name == "variant7":  # no object type for position and rotation
        assert "object_type" not in s.stages["position"]["condition"] + s.stages["rotation"]["condition"]
        assert "object_type" in s.stages["posture"]["condition"]
    if name == "variant4":
        assert s.stages["position"]["condition"] == ["posture", "grasp_type", "object_type", "object_grasp_size"]
    assert instantiate(_compose(f"sampler={name}", "sampler.rotation_head=nn").sampler, hand=shadow).rotation_head == "nn"


def test_bad_stage_configs_are_clear_errors(shadow):
    with pytest.raises(ValueError, match="condition 'position' is not produced by an earlier stage"):
        GraspSampler(shadow, {"a": {"targets": ["posture", "rotation"], "condition": ["position"]},
                              "b": {"targets": ["position"], "condition": []}})
    with pytest.raises(ValueError, match="a complete grasp needs"):
        GraspSampler(shadow, {"a": {"targets": ["posture"], "condition": ["grasp_type"]}})
    with pytest.raises(ValueError, match="no training grasps"):
        GraspSampler(shadow, {"a": {"targets": ["posture", "position", "rotation"], "condition": []}}).fit(
            _data(16)[:0], OBJECTS, TYPES, seed=0, progress=False)
    with pytest.raises(ValueError, match="rotation_head='quat'"):
        GraspSampler(shadow, {"a": {"targets": ["posture", "position", "rotation"], "condition": []}},
                     rotation_head="quat").fit(_data(16), OBJECTS, TYPES, seed=0, progress=False)


@pytest.fixture(scope="module")
def trained(shadow):
    cfg = _compose("sampler=model3", "sampler.epochs=300")
    s = instantiate(cfg.sampler, hand=shadow)
    with torch.random.fork_rng():
        torch.set_num_threads(1)
        return s.fit(_data(), OBJECTS, TYPES, seed=0, progress=False)


def test_cascade_samples_complete_grasps_and_learns_rotations(trained, tmp_path, shadow):
    cond = trained.condition("tripod", "box_medium", 0.026, n=200)
    assert torch.allclose(cond[schema.GRASP_SIZE], torch.full((200,), 0.021))  # s - 0.5 cm
    assert torch.allclose(cond[schema.OBJECT_GRASP_SIZE], torch.full((200,), 0.036))  # s + 1.0 cm
    out = trained.sample(cond, torch.Generator().manual_seed(0))
    assert out[schema.POSTURE].shape == (200, 24) and out[schema.POSITION].shape == (200, 3)
    assert torch.allclose(out[schema.ROTATION].norm(dim=-1), torch.ones(200), atol=1e-5)
    target = torch.tensor([0.0, 0.6, 0.0, 0.8])
    assert float((out[schema.ROTATION] @ target).pow(2).mean()) > 0.8  # learnt this object's rotation
    # Each stage is a TensorDictModule reading condition keys and writing its part.
    pos = trained.stage("position")
    assert "posture" in pos.in_keys and pos.out_keys == ["position"]
    # Save / load (weights_only) gives the same samples for the same generator.
    trained.save(tmp_path)
    again = load_sampler(tmp_path, shadow).sample(cond, torch.Generator().manual_seed(0))
    torch.testing.assert_close(again[schema.POSITION], out[schema.POSITION])


def test_the_generator_is_an_argument_of_the_call(trained):
    """Every draw comes from the call's generator: the same seed gives the same grasps (``sample``, the
    module call or one stage), and the global RNG is neither used nor moved."""
    cond = trained.condition("tripod", "box_medium", 0.026, n=50)
    state = torch.random.get_rng_state()
    a = trained.sample(cond.clone(), torch.Generator().manual_seed(5))
    assert torch.equal(torch.random.get_rng_state(), state)
    b = trained(cond.clone(), generator=torch.Generator().manual_seed(5))
    for key in (schema.POSTURE, schema.POSITION, schema.ROTATION):
        assert torch.equal(a[key], b[key]), key
    assert not torch.equal(a[schema.POSITION], trained.sample(cond.clone(), torch.Generator().manual_seed(6))[schema.POSITION])
    stage = trained.stage("position")
    once, twice = (stage(a.clone(), generator=torch.Generator().manual_seed(7))[schema.POSITION] for _ in range(2))
    assert torch.equal(once, twice)


def test_positions_come_out_in_metres(trained):
    """The stages work in normalised units (positions in the unit sphere); the samples must be metres in
    the hand frame: near the training positions (centre [0, -5, 10] cm, 1 cm spread), not near 0 +- 1."""
    pos = trained.sample(trained.condition("tripod", "box_medium", 0.026, n=500), torch.Generator().manual_seed(1))
    pos, data = pos[schema.POSITION], _data()[schema.POSITION]
    assert float((pos.mean(0) - data.mean(0)).norm()) < 0.01
    assert 0.002 < float(pos.std(0).max()) < 0.03
    assert float((pos - data.mean(0)).norm(dim=-1).max()) < 0.1


def test_test_time_offsets_data_per_type_and_thesis(trained, shadow):
    """Default: the data's median Gs - s and Os - s per grasp type; ``thesis``: its constants for all."""
    assert trained.test_offsets == "data"
    assert trained.info["data_offsets"]["tip_pinch"]["grasp_size"] == pytest.approx(0.005, abs=1e-6)
    cond = trained.condition(["tripod", "tip_pinch"], "box_medium", 0.026)
    torch.testing.assert_close(cond[schema.GRASP_SIZE], torch.tensor([0.021, 0.031]))
    torch.testing.assert_close(cond[schema.OBJECT_GRASP_SIZE], torch.tensor([0.036, 0.036]))
    trained.test_offsets = "thesis"
    try:
        torch.testing.assert_close(trained.condition(["tripod", "tip_pinch"], "box_medium", 0.026)[schema.GRASP_SIZE],
                                   torch.tensor([0.021, 0.021]))
    finally:
        trained.test_offsets = "data"
    with pytest.raises(ValueError, match="test_offsets='median'"):
        GraspSampler(shadow, trained.stages, test_offsets="median")


def test_rotation_diagnosis(trained):
    """The rotation stage's latent use and concentration: one KL per latent dimension, angles in degrees."""
    d = trained.rotation_diagnosis(_data(), torch.Generator().manual_seed(0))
    assert d["stage"] == "rotation" and len(d["kl_per_dim"]) == trained.latent_dim == len(d["latent_move_per_dim_deg"])
    assert all(k >= 0 for k in d["kl_per_dim"]) and 0 <= d["latent_move_deg"] <= 180
    # the rotation is a fixed quaternion per object: a concentrated head, samples near their mean
    assert d["kappa"]["median"] > 10 and d["sample_spread_deg"] < 60


def test_unknown_grasp_type_and_side_size_outside_training(trained):
    with pytest.raises(ValueError, match="unknown grasp type 'lateral'.*trained on"):
        trained.condition("lateral", "box_medium", 0.026)
    with pytest.raises(ValueError, match="unknown object 'mug'"):
        trained.condition("tripod", "mug", 0.026)
    with pytest.warns(UserWarning, match=r"side size 8.00 cm for object 'box_medium' is outside the trained range 2.5\d-2.70 cm"):
        trained.condition("tripod", "box_medium", 0.08)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        trained.condition("tripod", "box_medium", 0.026)
