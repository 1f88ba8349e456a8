"""The silent failures of a run dir, each with a clear outcome: a killed rerun never looks finished and
reports name every run they skip; metrics are strict JSON; run files follow the umask; the run dir is
printed; corrupt JSON in a user's folder is named."""

import json
import os
import shutil
import stat
import subprocess
from pathlib import Path

import pytest
import torch
from omegaconf import OmegaConf

from tensorsyn.runs import (
    atomic_write_text, finished_runs, json_text, read_json, read_metrics, skipped_note, start_run,
)
from tensorsyn.synergy.report import write_report

ROOT = Path(__file__).resolve().parents[1]

ROW = {"model": "pca", "latent_dim": 2, "joints": "independent", "reconstruction_mse_deg2": 10.0,
       **{f"smoothness_mean_n{n}": 5.0 for n in (5, 15, 25)}, **{f"smoothness_std_n{n}": 1.0 for n in (5, 15, 25)}}


def _cfg():
    return OmegaConf.create({"seed": 3})


def _strict(text):
    """json.loads that refuses NaN / Infinity, as a non-Python JSON parser does."""
    def refuse(name):
        raise ValueError(f"non-standard JSON constant {name}")
    return json.loads(text, parse_constant=refuse)


def _finished(run_dir, row=ROW):
    with start_run(_cfg(), "synergy", run_dir=run_dir) as run:
        torch.save({"weights": 1}, run_dir / "model.pt")
        run.finish(row)


def test_killed_rerun_is_running_not_the_old_ok_and_the_report_names_it(tmp_path, capsys):
    sweep = tmp_path / "sweep"
    _finished(sweep / "good")
    _finished(sweep / "rerun", {**ROW, "model": "old_model"})
    assert read_json(sweep / "rerun" / "run.json")["status"] == "ok"

    killed = start_run(_cfg(), "synergy", run_dir=sweep / "rerun")  # held: a collected one would record "failed"
    run = killed.__enter__()  # then killed outright (SIGKILL, OOM): the with-block never exits
    record = read_json(run.dir / "run.json")
    assert record["status"] == "running" and "metrics" in record and record["metrics"] is None
    assert not (run.dir / "metrics.json").exists() and not (run.dir / "model.pt").exists()
    assert read_json(run.dir / "metrics.json.previous")["model"] == "old_model" and (run.dir / "model.pt.previous").exists()

    ok, skipped = finished_runs(sweep, "metrics.json")
    assert ok == [sweep / "good"] and [s.dir for s in skipped] == [sweep / "rerun"]
    assert "status running: killed" in skipped[0].reason
    outputs = write_report(sweep)
    page = outputs["reconstruction table"].read_text()
    assert "`rerun` (run.json status running: killed, or still running)" in page and "old_model" not in page
    killed.__exit__(None, None, None)  # the test's own clean-up, not part of the scenario


def test_every_skipped_run_is_named_with_its_reason(tmp_path):
    _finished(tmp_path / "good")
    with pytest.raises(KeyboardInterrupt):
        with start_run(_cfg(), "synergy", run_dir=tmp_path / "interrupted"):
            raise KeyboardInterrupt
    (tmp_path / "no_metrics").mkdir()
    atomic_write_text(tmp_path / "no_metrics" / "run.json", json.dumps({"status": "ok"}))
    (tmp_path / "torn").mkdir()
    (tmp_path / "torn" / "metrics.json").write_text("{}")
    (tmp_path / "torn" / "run.json").write_text('{"status": "o')  # truncated
    ok, skipped = finished_runs(tmp_path, "metrics.json")
    assert ok == [tmp_path / "good"]
    reasons = {s.dir.name: s.reason for s in skipped}
    assert reasons["interrupted"] == "run.json status failed: KeyboardInterrupt: "
    assert reasons["no_metrics"] == "no metrics.json"
    assert reasons["torn"].startswith(f"run.json unreadable: {tmp_path / 'torn' / 'run.json'}: not valid JSON")
    note = skipped_note(skipped, tmp_path)
    assert note.startswith("Skipped 3 run(s)") and all(f"`{name}`" in note for name in reasons)


def test_metrics_with_nan_are_strict_json_with_the_reason(tmp_path):
    metrics = {"success_rate": 0.0, "oriented_share": float("nan"), "curve": [1.0, float("inf")],
               "random": {"oriented_share": torch.tensor(float("nan"))}}
    with start_run(_cfg(), "tog", run_dir=tmp_path) as run:
        run.finish(metrics)
    for name in ("metrics.json", "run.json"):
        _strict((tmp_path / name).read_text())  # raises on NaN / Infinity
    saved = _strict((tmp_path / "metrics.json").read_text())
    assert saved["oriented_share"] is None and saved["curve"] == [1.0, None] and saved["random"]["oriented_share"] is None
    assert set(saved["nulls"]) == {"oriented_share", "curve/1", "random/oriented_share"}
    assert saved["nulls"]["oriented_share"].startswith("NaN: undefined") and "inf" in saved["nulls"]["curve/1"]
    back = read_metrics(tmp_path)  # a report reads the NaNs back
    assert back["oriented_share"] != back["oriented_share"] and back["curve"][1] != back["curve"][1]
    assert "nulls" not in back and back["success_rate"] == 0.0
    with pytest.raises(ValueError):
        json.dumps({"x": float("nan")}, allow_nan=False)  # what json_text guards against
    assert _strict(json_text({"x": float("nan")})) == {"x": None, "nulls": {"x": "NaN: undefined for this run (e.g. a rate or mean over no cases)"}}


def test_run_files_follow_the_umask(tmp_path):
    old = os.umask(0o002)
    try:
        with start_run(_cfg(), "exp", run_dir=tmp_path) as run:
            run.finish({"loss": 1.0})
        modes = {p.name: stat.S_IMODE(p.stat().st_mode) for p in (tmp_path / "run.json", tmp_path / "metrics.json")}
        assert modes == {"run.json": 0o664, "metrics.json": 0o664}
        os.umask(0o077)
        assert stat.S_IMODE(atomic_write_text(tmp_path / "private.txt", "x").stat().st_mode) == 0o600
    finally:
        os.umask(old)


def test_the_run_dir_is_printed_last_finished_or_not(tmp_path, capsys):
    with start_run(_cfg(), "exp", run_dir=tmp_path / "a") as run:
        run.finish({"loss": 1.0})
        print("results")
    assert capsys.readouterr().out.splitlines()[-2:] == ["results", f"run dir: {tmp_path / 'a'}"]
    with pytest.raises(RuntimeError):
        with start_run(_cfg(), "exp", run_dir=tmp_path / "b"):
            raise RuntimeError("boom")
    assert capsys.readouterr().out.splitlines()[-1] == f"run dir: {tmp_path / 'b'}"


def test_truncated_shard_manifest_is_named(tmp_path):
    from tensorsyn.data.shards import ShardDir

    ShardDir(tmp_path / "shards", {"seed": 0})
    manifest = tmp_path / "shards" / "manifest.json"
    manifest.write_text(manifest.read_text()[:-5])
    for open_it in (lambda: ShardDir(tmp_path / "shards"), lambda: ShardDir(tmp_path / "shards", {"seed": 0})):
        with pytest.raises(ValueError, match=f"{manifest}: not valid JSON .*truncated or corrupt"):
            open_it()


def test_rendering_log_tells_the_makefile_from_the_user_and_the_automatic_choice(monkeypatch):
    from tensorsyn import headless

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("PYOPENGL_PLATFORM", raising=False)
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    monkeypatch.setenv(headless.GL_SOURCE, "Makefile")
    assert headless.choose_backend() == "MUJOCO_GL=osmesa (set by the Makefile)"
    monkeypatch.delenv(headless.GL_SOURCE)
    assert headless.choose_backend() == "MUJOCO_GL=osmesa (set by the user)"
    monkeypatch.delenv("MUJOCO_GL")
    monkeypatch.setattr(headless, "_egl_works", lambda: False)
    assert headless.choose_backend() == "MUJOCO_GL=osmesa (no DISPLAY; no EGL device initialised)"


@pytest.mark.skipif(shutil.which("make") is None, reason="no make")
@pytest.mark.parametrize("user_gl, expected", [(None, "osmesa Makefile"), ("egl", "egl -")])
def test_the_makefile_marks_its_gl_default_and_leaves_the_users(user_gl, expected):
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "TENSORSYN_GL_SOURCE")}
    if user_gl:
        env["MUJOCO_GL"] = user_gl
    show = 'gl: ; @echo "$$MUJOCO_GL $${TENSORSYN_GL_SOURCE:--}"'
    out = subprocess.run(["make", "-s", "-C", str(ROOT), "--eval", show, "gl"], env=env, capture_output=True,
                         text=True, timeout=30, check=True)
    assert out.stdout.strip() == expected


def test_a_logger_that_cannot_be_built_fails_the_run(tmp_path):
    cfg = OmegaConf.create({"seed": 0, "logger": {"_target_": "no_such_module.Logger"}})
    with pytest.raises(Exception, match="no_such_module"):
        with start_run(cfg, "exp", run_dir=tmp_path):
            pass
    record = json.loads((tmp_path / "run.json").read_text())
    assert record["status"] == "failed" and "no_such_module" in record["error"]
