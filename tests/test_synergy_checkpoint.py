"""Synergy checkpoints: weights_only round trip, atomic writes, hand checks."""

from pathlib import Path

import pytest
import torch
from hydra.utils import instantiate
from omegaconf import OmegaConf

from tensorsyn.synergy import load, smoothness
from tensorsyn.synergy.synthetic import synthetic_grasps

CONF = Path(__file__).resolve().parents[1] / "conf"
HAND = instantiate(OmegaConf.load(CONF / "hand/shadow.yaml"))
MODEL_NAMES = ["pca", "ae", "vae", "cvae", "bcgplvm_linear", "bcgplvm_mlp", "bcgplvm_rbf"]
FEW_EPOCHS = {"pca": {}, "bcgplvm": dict(epochs=3, pretrain_epochs=3)}


pytestmark = pytest.mark.usefixtures("one_thread")


@pytest.fixture(scope="module")
def data():
    return synthetic_grasps(HAND, 120, noise=0.01)


def trained(name, data):
    cfg = OmegaConf.merge(OmegaConf.load(CONF / f"model/{name}.yaml"), FEW_EPOCHS.get(name.split("_")[0], dict(epochs=3)))
    return instantiate(cfg, hand=HAND).fit(data, seed=0, progress=False)


def other_hand(name="other_hand"):
    """The Shadow hand with two joints swapped: same size, different joint order."""
    cfg = OmegaConf.load(CONF / "hand/shadow.yaml")
    cfg.name = name
    cfg.joints[2], cfg.joints[3] = cfg.joints[3], cfg.joints[2]
    return instantiate(cfg)


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_round_trip_gives_identical_encodes_and_decodes(name, data, tmp_path):
    model = trained(name, data)
    path = model.save(tmp_path)
    assert path == tmp_path / "model.pt" and [p.name for p in tmp_path.iterdir()] == ["model.pt"]
    payload = torch.load(path, weights_only=True)
    assert payload["hand"] == "shadow" and payload["joints"] == list(HAND.joints)
    assert payload["config"] == model.config and payload["config"]["_target_"].startswith("tensorsyn.synergy.")
    assert torch.equal(payload["state_dict"]["posture_mean"], model.posture_mean)
    assert torch.equal(payload["state_dict"]["posture_std"], model.posture_std)
    assert torch.equal(payload["state_dict"]["condition_values"], model.condition_values)

    for loaded in (load(tmp_path), load(path, hand=HAND)):
        assert type(loaded) is type(model) and not loaded.training and loaded.config == model.config
        condition = model.condition_of(data)
        z = torch.randn(30, 2)
        c = None if condition is None else condition[:30]
        assert torch.equal(loaded.decode(z, c), model.decode(z, c))
        assert torch.equal(loaded.encode(data["posture"], condition)[0], model.encode(data["posture"], condition)[0])
        assert smoothness(loaded, n=5) == smoothness(model, n=5)


def test_cvae_round_trip_keeps_training_conditions(data, tmp_path):
    model = trained("cvae", data)
    model.save(tmp_path)
    loaded = load(tmp_path)
    assert len(loaded.condition_values) == len(torch.unique(model.condition_of(data), dim=0)) == 9
    assert loaded.condition_keys == ["object_shape", "object_size"]
    assert loaded.condition_slices == {"object_shape": slice(0, 3), "object_size": slice(3, 4)}


def test_load_refuses_a_checkpoint_from_another_hand(data, tmp_path):
    trained("pca", data).save(tmp_path)
    with pytest.raises(ValueError, match=r"trained on hand 'shadow'.*do not match hand 'other_hand'"):
        load(tmp_path, hand=other_hand())


def test_save_is_atomic(data, tmp_path, monkeypatch):
    model = trained("pca", data)
    model.save(tmp_path)
    before = (tmp_path / "model.pt").read_bytes()

    def crash(obj, f, *args, **kwargs):
        f.write(b"partial")
        raise OSError("disk full")

    monkeypatch.setattr(torch, "save", crash)
    with pytest.raises(OSError, match="disk full"):
        model.save(tmp_path)
    assert (tmp_path / "model.pt").read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["model.pt"]


def test_load_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="no synergy checkpoint"):
        load(tmp_path)
    torch.save({"format": 1, "config": {"_target_": "collections.OrderedDict"}, "hand": "shadow",
                "joints": list(HAND.joints), "dims": {}, "state_dict": {}}, tmp_path / "model.pt")
    with pytest.raises(ValueError, match="is not a synergy model"):
        load(tmp_path)


def test_untrained_model_cannot_be_saved(tmp_path):
    with pytest.raises(RuntimeError, match="not trained"):
        instantiate(OmegaConf.load(CONF / "model/pca.yaml"), hand=HAND).save(tmp_path)


def test_load_checks_the_target_by_name_before_importing_it(tmp_path, monkeypatch):
    """A checkpoint naming another module's class: refused with the allowed ones, and the module is never
    imported (its import side effect, creating a file, does not happen)."""
    import sys

    marker = tmp_path / "imported"
    (tmp_path / "evil_model.py").write_text(f"open({str(marker)!r}, 'w').close()\nclass Model:\n    pass\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    run = tmp_path / "run"
    run.mkdir()
    torch.save({"format": 1, "config": {"_target_": "evil_model.Model"}, "hand": "shadow",
                "joints": list(HAND.joints), "dims": {}, "state_dict": {}}, run / "model.pt")
    with pytest.raises(ValueError, match=r"_target_ 'evil_model.Model' is not a synergy model; allowed .*"
                                         r"tensorsyn\.synergy\.CVAE.*tensorsyn\.synergy\.pca\.PCA"):
        load(run)
    assert not marker.exists() and "evil_model" not in sys.modules
