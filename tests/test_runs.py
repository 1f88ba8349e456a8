"""The run preamble: run.json says ok only for a finished run, the data config reads every format,
the command line suggests the nearest key, rendering is headless by default."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from tensorsyn.cli import suggest_overrides
from tensorsyn.hands.mjcf import joint_limits
from tensorsyn.data import DatasetError, bundled_dataset_path, load_dataset, load_dataset_config, schema, write_grasps_csv
from tensorsyn.runs import start_run

ROOT = Path(__file__).resolve().parents[1]


def _cfg(**extra):
    return OmegaConf.create({"seed": 7, "logger": {"_target_": "torchrl.record.loggers.CSVLogger"}, **extra})


def test_finished_run_records_ok_with_versions_and_metrics(tmp_path):
    with start_run(_cfg(), "exp", run_dir=tmp_path) as run:
        a = torch.rand(1).item()
        run.finish({"loss": 0.5, "nested": {"x": 1}}, {"fingerprint": "abc"})
    with start_run(_cfg(), "exp", run_dir=tmp_path / "again"):
        assert torch.rand(1).item() == a  # seeded from cfg.seed
    record = json.loads((tmp_path / "run.json").read_text())
    assert record["status"] == "ok" and record["seed"] == 7 and record["metrics"]["loss"] == 0.5
    assert len(record["git"]["commit"]) == 40 and isinstance(record["git"]["dirty"], bool)
    assert record["python"].count(".") == 2 and record["numpy"] == np.__version__
    assert record["data_manifest"] == {"fingerprint": "abc"}
    assert json.loads((tmp_path / "metrics.json").read_text())["nested"] == {"x": 1}
    assert (tmp_path / "exp" / "scalars" / "exp" / "nested" / "x.csv").read_text().strip() == "0,1.0"


def test_crash_after_finish_keeps_metrics_but_says_failed(tmp_path):
    """Figures come after run.finish: a render crash must not lose the metrics nor look like a finished run."""
    with pytest.raises(RuntimeError, match="no GL"):
        with start_run(_cfg(), "exp", run_dir=tmp_path) as run:
            run.finish({"loss": 0.5})
            raise RuntimeError("no GL")
    record = json.loads((tmp_path / "run.json").read_text())
    assert record["status"] == "failed" and record["error"] == "RuntimeError: no GL"
    assert record["metrics"] == {"loss": 0.5} and (tmp_path / "metrics.json").exists()


def test_run_without_finish_is_failed(tmp_path):
    with start_run(_cfg(), "exp", run_dir=tmp_path):
        pass
    assert json.loads((tmp_path / "run.json").read_text())["status"] == "failed"


def test_data_config_reads_dataset_dir_csv_npz_and_bundled(shadow, tmp_path):
    bundled, _ = load_dataset(bundled_dataset_path(shadow.name), shadow)
    verified = bundled[bundled[schema.VERIFIED]]
    td, manifest = load_dataset_config(OmegaConf.create({"path": None}), shadow)
    assert torch.equal(td[schema.POSTURE], verified[schema.POSTURE]) and manifest["objects"]
    td, _ = load_dataset_config(OmegaConf.create({"path": str(bundled_dataset_path(shadow.name)),
                                                  "verified_only": False}), shadow)
    assert len(td) == len(bundled)
    limits = joint_limits(shadow)
    inside = ((verified[schema.POSTURE] >= limits[:, 0]) & (verified[schema.POSTURE] <= limits[:, 1])).all(1)
    few = verified[inside][:20]
    csv = write_grasps_csv(few, tmp_path / "g.csv", shadow, angle_unit="deg")
    td, manifest = load_dataset_config(OmegaConf.create({"path": str(csv), "angle_unit": "deg"}), shadow)
    assert len(td) == 20 and manifest["source"] == str(csv.resolve()) and manifest["fingerprint"]
    torch.testing.assert_close(td[schema.POSTURE], few[schema.POSTURE], atol=1e-5, rtol=0)
    npz = tmp_path / "g.npz"
    np.savez(npz, posture=few[schema.POSTURE].numpy(), joint_names=np.array(shadow.joints),
             grasp_type=np.array([shadow.grasp_type_names[i] for i in few[schema.GRASP_TYPE].argmax(-1)]),
             object_shape=np.array([schema.OBJECT_SHAPES[i] for i in few[schema.OBJECT_SHAPE].argmax(-1)]),
             object_size=few[schema.OBJECT_SIZE].numpy())
    assert len(load_dataset_config(OmegaConf.create({"path": str(npz)}), shadow)[0]) == 20
    with pytest.raises(FileNotFoundError, match="data.path=.*nope.csv: no such file"):
        load_dataset_config(OmegaConf.create({"path": str(tmp_path / "nope.csv")}), shadow)
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(DatasetError, match="bad.npz: cannot read as NPZ"):
        load_dataset_config(OmegaConf.create({"path": str(tmp_path / "bad.npz")}), shadow)


def test_misspelled_overrides_get_the_nearest_name():
    assert "did you mean 'model.latent_dim'" in suggest_overrides("synergy", ["model.latentdim=3"])
    assert "did you mean model=cvae" in suggest_overrides("synergy", ["model=cvea"])
    assert "did you mean 'data.path'" in suggest_overrides("synergy", ["model=pca", "data.pth=x.csv"])
    assert suggest_overrides("synergy", ["model=pca,ae", "model.latent_dim=3", "+foo=1", "hydra.run.dir=x"]) is None


def test_bad_data_path_fails_in_one_line_and_headless_by_default(tmp_path):
    """No MUJOCO_GL and no DISPLAY: the launcher picks an offscreen backend itself and says which."""
    env = {"PATH": "/usr/bin:/bin", "PYTHONPATH": str(ROOT), "WANDB_MODE": "offline"}
    out = subprocess.run([sys.executable, str(ROOT / "launchers" / "synergy.py"), f"hydra.run.dir={tmp_path}",
                          f"data.path={tmp_path / 'missing.csv'}"], cwd=ROOT, capture_output=True, text=True,
                         timeout=120, env=env)
    assert out.returncode == 1
    assert out.stderr.strip().splitlines()[-1] == f"error: data.path={tmp_path / 'missing.csv'}: no such file or directory"
    assert "Traceback" not in out.stderr and "GLFW" not in out.stderr
    assert json.loads((tmp_path / "run.json").read_text())["status"] == "failed"
    assert "rendering: MUJOCO_GL=" in (tmp_path / "synergy.log").read_text()


def test_reports_skip_failed_runs_and_say_so(tmp_path, caplog):
    from tensorsyn.synergy.report import collect_metrics

    for name, status in (("good", "ok"), ("crashed", "failed")):
        (tmp_path / name).mkdir()
        (tmp_path / name / "metrics.json").write_text(json.dumps({"model": name, "latent_dim": 2}))
        (tmp_path / name / "run.json").write_text(json.dumps({"status": status}))
    with caplog.at_level("WARNING"):
        rows, note = collect_metrics(tmp_path)
    assert [r["model"] for r in rows] == ["good"]
    assert note == f"Skipped 1 run(s) under {tmp_path}: `crashed` (run.json status failed)" and note in caplog.text
