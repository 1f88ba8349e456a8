"""Each logger config writes inside the run dir it is given; wandb stays offline."""

from pathlib import Path

from omegaconf import OmegaConf

from tensorsyn.logging import build_logger

CONF = Path(__file__).resolve().parents[1] / "conf"


def _log(name, run_dir):
    logger = build_logger(OmegaConf.load(CONF / "logger" / f"{name}.yaml"), run_dir, "exp")
    logger.log_scalar("loss", 0.5, step=0)
    return logger


def test_csv_logger_writes_scalars(tmp_path):
    _log("csv", tmp_path)
    assert (tmp_path / "exp" / "scalars" / "loss.csv").read_text().strip() == "0,0.5"


def test_tensorboard_logger_writes_events(tmp_path):
    _log("tensorboard", tmp_path).experiment.flush()
    assert list((tmp_path / "exp").glob("events.out.tfevents.*"))


def test_wandb_logger_runs_offline_in_run_dir(tmp_path, monkeypatch):
    # An unreachable server: any attempt to go online would fail the run.
    monkeypatch.setenv("WANDB_BASE_URL", "http://127.0.0.1:9")
    for var, value in {"WANDB_MODE": "offline", "WANDB_SILENT": "true", "WANDB_CONSOLE": "off",
                       "WANDB_DISABLE_GIT": "true", "WANDB_CACHE_DIR": str(tmp_path / "cache"),
                       "WANDB_CONFIG_DIR": str(tmp_path / "config"), "WANDB_DATA_DIR": str(tmp_path / "data")}.items():
        monkeypatch.setenv(var, value)
    logger = _log("wandb", tmp_path)
    try:
        assert logger.experiment.offline
    finally:
        logger.experiment.finish()
    runs = list((tmp_path / "wandb").glob("offline-run-*"))
    assert len(runs) == 1 and list(runs[0].glob("run-*.wandb"))


# One dashboard run per Hydra job: a 3-job multirun (in one process with Hydra's default launcher,
# and in a 2-worker pool where a worker runs several jobs) leaves 3 runs, each with its own metrics.
ROOT = CONF.parent
LATENT_DIMS = (1, 2, 3)


def _sweep(tmp_path, logger, *extra):
    import subprocess
    import sys

    env = {"PATH": "/usr/bin:/bin", "PYTHONPATH": str(ROOT), "MUJOCO_GL": "osmesa", "WANDB_MODE": "offline",
           "WANDB_SILENT": "true", "WANDB_BASE_URL": "http://127.0.0.1:9", "WANDB_DISABLE_GIT": "true",
           "WANDB_CONFIG_DIR": str(tmp_path / "wandb_config"), "WANDB_CACHE_DIR": str(tmp_path / "wandb_cache"),
           "HOME": str(tmp_path)}
    cmd = [sys.executable, str(ROOT / "launchers" / "synergy.py"), "--multirun", "model=pca",
           f"model.latent_dim={','.join(map(str, LATENT_DIMS))}", "figures=false", "progress=false", "smoothness_grids=[5]",
           f"logger={logger}", f"hydra.sweep.dir={tmp_path / 'sweep'}", *extra]
    out = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300, env=env)
    assert out.returncode == 0, out.stderr[-3000:]
    return {d: tmp_path / "sweep" / f"pca_d{d}" for d in LATENT_DIMS}


def _check_wandb(jobs):
    from wandb_records import read_run

    for d, job in jobs.items():
        files = list(job.rglob("run-*.wandb"))
        assert len(files) == 1, (job, files)
        run = read_run(files[0])
        assert run["history"]["synergy/latent_dim"] == [d]  # its own job's metrics, nobody else's
        assert run["config"]["model"]["latent_dim"] == d and run["config"]["model"]["_target_"].endswith("PCA")
        assert f"model.latent_dim={d}" in run["name"] and run["group"] == "synergy/sweep"


def test_wandb_multirun_in_one_process_gives_one_run_per_job(tmp_path):
    _check_wandb(_sweep(tmp_path, "wandb"))


def test_wandb_multirun_in_a_pool_gives_one_run_per_job(tmp_path):
    _check_wandb(_sweep(tmp_path, "wandb", "hydra/launcher=local_pool", "hydra.launcher.n_jobs=2"))


def test_tensorboard_multirun_gives_one_run_per_job(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    for d, job in _sweep(tmp_path, "tensorboard").items():
        events = list((job / "synergy").glob("events.out.tfevents.*"))
        assert len(events) == 1
        acc = EventAccumulator(str(events[0]))
        acc.Reload()
        assert [e.value for e in acc.Scalars("synergy/latent_dim")] == [d]


def test_csv_multirun_gives_one_run_per_job(tmp_path):
    for d, job in _sweep(tmp_path, "csv").items():
        assert (job / "synergy" / "scalars" / "synergy" / "latent_dim.csv").read_text().strip() == f"0,{float(d)}"
