"""launchers/datagen.py resumes: kill -9 in the middle, rerun the same command, get the same dataset."""

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TINY = ["dataset.grasps_per_cell=1", "dataset.habits=2", "dataset.grasp_types=[tip_pinch]",
        "dataset.objects=[ball_small]", "dataset.ik_batch=1", "progress=false"]  # 2 habit IK shards, their verification, 1 verification


def _cmd(shards, run_dir):
    return [sys.executable, str(ROOT / "launchers" / "datagen.py"), *TINY, f"shards_root={shards}", f"hydra.run.dir={run_dir}"]


def _fingerprint(run_dir):
    return json.loads((run_dir / "dataset" / "manifest.json").read_text())["fingerprint"]


def _recorded(shards):
    manifests = list(Path(shards).glob("*/manifest.json"))
    try:
        return json.loads(manifests[0].read_text())["shards"] if manifests else {}
    except (json.JSONDecodeError, KeyError):
        return {}


def test_datagen_killed_then_rerun_gives_the_identical_dataset(tmp_path):
    env = {**os.environ, "MUJOCO_GL": "osmesa", "PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1"}
    ref = subprocess.run(_cmd(tmp_path / "ref_shards", tmp_path / "ref"), cwd=ROOT, env=env, capture_output=True,
                         text=True, timeout=600)
    assert ref.returncode == 0, ref.stderr[-3000:]
    manifest = json.loads((tmp_path / "ref" / "dataset" / "manifest.json").read_text())  # the yield table, saved twice
    with open(tmp_path / "ref" / "yield.csv") as f:
        assert [int(r["verified"]) for r in csv.DictReader(f)] == [c["verified"] for c in manifest["yield"]]
    assert sum(c["verified"] for c in manifest["yield"]) == manifest["verified"]

    shards = tmp_path / "shards"
    proc = subprocess.Popen(_cmd(shards, tmp_path / "killed"), cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.time() + 300
    while "habit_00000" not in _recorded(shards) and proc.poll() is None and time.time() < deadline:
        time.sleep(0.2)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the run finished before it could be killed"
    kept = _recorded(shards)
    assert "habit_00000" in kept and "verify_00000" not in kept and not (tmp_path / "killed" / "dataset").exists()
    first = next(shards.glob("*/shards/habit_00000.pt")).stat().st_mtime_ns

    again = subprocess.run(_cmd(shards, tmp_path / "resumed"), cwd=ROOT, env=env, capture_output=True, text=True,
                           timeout=600)
    assert again.returncode == 0, again.stderr[-3000:]
    assert next(shards.glob("*/shards/habit_00000.pt")).stat().st_mtime_ns == first  # not recomputed
    assert _fingerprint(tmp_path / "resumed") == _fingerprint(tmp_path / "ref")
