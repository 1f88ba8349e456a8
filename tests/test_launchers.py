"""The launchers run end to end through Hydra, with command-line overrides, and leave a full run dir."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _run(script, *overrides, tmp_path):
    cmd = [sys.executable, str(ROOT / "launchers" / script), f"hydra.run.dir={tmp_path}", "progress=false", *overrides]
    out = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    return out.stdout


def test_datagen_with_overrides_writes_dataset_and_run_record(tmp_path):
    stdout = _run("datagen.py", "dataset.grasps_per_cell=1", "dataset.habits=2", "seed=3",
                  "dataset.grasp_types=[tip_pinch]", "dataset.objects=[box_small]", tmp_path=tmp_path)
    assert "physics verification:" in stdout and "tip_pinch" in stdout
    record = json.loads((tmp_path / "run.json").read_text())
    assert record["seed"] == 3 and record["data_manifest"]["seed"] == 3
    assert record["config"]["dataset"]["grasps_per_cell"] == 1
    assert (tmp_path / "dataset" / "manifest.json").exists()
    assert (tmp_path / ".hydra" / "config.yaml").exists()
    assert (tmp_path / "datagen" / "scalars" / "datagen" / "verified.csv").exists()  # csv logger in the run dir


def test_synergy_launcher_and_report(tmp_path):
    """Train PCA on the bundled dataset, evaluate, draw figures; the report turns the run into a table."""
    run = tmp_path / "sweep" / "pca_d2"
    _run("synergy.py", "model=pca", "logger=csv", tmp_path=run)
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["model"] == "pca" and metrics["latent_dim"] == 2
    assert metrics["smoothness_mean_n5"] > metrics["smoothness_mean_n15"] > metrics["smoothness_mean_n25"] > 0
    for name in ("model.pt", "decoded_grid.png", "latent_scatter.png", "run.json"):
        assert (run / name).exists(), name
    from tensorsyn.synergy import load

    assert load(run).latent_dim == 2
    out = subprocess.run([sys.executable, str(ROOT / "launchers" / "report.py"), f"sweep_dir={tmp_path / 'sweep'}"],
                         cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "| pca |" in (tmp_path / "sweep" / "smoothness_table.md").read_text()
    assert (tmp_path / "sweep" / "reconstruction_error.png").exists()
