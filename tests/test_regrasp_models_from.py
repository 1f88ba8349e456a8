"""regrasp.models_from: the regrasp takes the synergy sweep's trained models (same config, seed and
dataset) instead of training them again, and names what it could not find."""

import json

import pytest
import torch
from omegaconf import OmegaConf

from tensorsyn.regrasp.models import train_models
from tensorsyn.synergy import PCA
from tensorsyn.synergy.synthetic import synthetic_grasps
from tests.conftest import CONF


def test_models_come_from_the_matching_synergy_run(tmp_path, shadow):
    td = synthetic_grasps(shadow, 60)
    trained = PCA(shadow, 2).fit(td, seed=3)
    for name, seed, fingerprint in (("pca_s3", 3, "abc"), ("pca_s4", 4, "abc"), ("pca_s3_other_data", 3, "xyz")):
        run = tmp_path / name
        run.mkdir()
        (trained if name == "pca_s3" else PCA(shadow, 2).fit(synthetic_grasps(shadow, 60, seed=1), seed=seed)).save(run)
        (run / "run.json").write_text(json.dumps({"status": "ok", "seed": seed, "data_manifest": {"fingerprint": fingerprint}}))
    cfgs = {"pca": OmegaConf.load(CONF / "model" / "pca.yaml")}
    models = train_models(["pca", "joint"], cfgs, shadow, td, seed=3, progress=False, models_from=tmp_path, fingerprint="abc")
    assert models["joint"] is None
    z = torch.rand(5, 2)
    torch.testing.assert_close(models["pca"].decode(z), trained.decode(z))
    with pytest.raises(ValueError, match=r"regrasp.models_from=.*no finished synergy run trained models.pca .* seed 5"):
        train_models(["pca"], cfgs, shadow, td, seed=5, progress=False, models_from=tmp_path, fingerprint="abc")
    cfgs["pca"].latent_dim = 3  # another config: not the same model
    with pytest.raises(ValueError, match="models.pca"):
        train_models(["pca"], cfgs, shadow, td, seed=3, progress=False, models_from=tmp_path, fingerprint="abc")
