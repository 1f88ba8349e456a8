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
