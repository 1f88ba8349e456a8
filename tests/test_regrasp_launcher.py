"""Smoke run of the regrasp launcher (few pairs, two models) and its report through launchers/report.py."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def test_regrasp_launcher_smoke_run_and_report(tmp_path):
    run = tmp_path / "run"
    cmd = [sys.executable, str(ROOT / "launchers" / "regrasp.py"), f"hydra.run.dir={run}", "progress=false",
           "regrasp.pairs=3", "regrasp.runs=2", "regrasp.models=[pca,cvae,joint]",
           "regrasp.condition_shift.object_size=-0.5", "models.cvae.epochs=20",
           "regrasp.protocol.steps_per_waypoint=20", "regrasp.protocol.hold_time=0.5"]
    out = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    assert "| cvae@object_size-0.5 |" in out.stdout
    record = json.loads((run / "run.json").read_text())
    assert record["config"]["regrasp"]["pairs"] == 3 and record["data_manifest"]["fingerprint"]
    metrics = record["metrics"]
    assert metrics["executions"] + metrics["excluded"] == 4 * 3 * 2
    with np.load(run / "regrasp_results.npz") as f:
        assert list(f["variants"]) == ["pca", "cvae", "cvae@object_size-0.5", "joint"]
        assert f["start_seed"].dtype == np.int64 and len(np.unique(f["start_seed"])) == len(np.unique(f["start"])) * 2
    models = json.loads((run / "regrasp_models.json").read_text())
    assert set(models) == {"pca", "cvae"} and models["pca"]["smoothness_mean_n15"] > 0
    assert (run / "regrasp" / "scalars" / "regrasp" / "executions_per_second.csv").exists()
    rep = subprocess.run([sys.executable, str(ROOT / "launchers" / "report.py"), "report=regrasp", f"sweep_dir={tmp_path}"],
                         cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert rep.returncode == 0, rep.stderr[-2000:]
    assert "| joint |" in rep.stdout
    for name in ("regrasp_report.md", "regrasp_success_box.png", "regrasp_correlation.png"):
        assert (run / name).exists(), name
    report = (run / "regrasp_report.md").read_text()
    assert "## Success by pair class" in report and "| joint |" in report.split("## Success by pair class")[1]
