"""What every run leaves in its Hydra run dir besides Hydra's own ``.hydra/`` (composed config).

The run preamble every launcher uses::

    with start_run(cfg, name="synergy") as run:    # run.dir, run.logger, run.seed; seeds random/numpy/torch
        ...
        run.finish(metrics, manifest)               # metrics.json + run.json status=ok, logger closed
        ...figures...                               # after the record: a crash here keeps the metrics

``run.json``: status (``ok`` | ``failed`` with the error), the seed, the composed config and the job's
overrides, the data manifest, the metrics, git commit and dirty flag, Python, numpy and package
versions, the GL backend. A run that raises, before or after :meth:`Run.finish`, is recorded as
``failed``, so a folder never looks like a finished run when it is not. Every file is written
atomically, so a crash never leaves a half-written record.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import platform
import random
import subprocess
import tempfile
import time
import traceback
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import IO, Any, Callable, Iterator

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from torchrl.record.loggers import Logger

from tensorsyn import headless

log = logging.getLogger(__name__)

RUN_RECORD = "run.json"
METRICS = "metrics.json"
_PACKAGES = ("tensorsyn", "torch", "torchrl", "tensordict", "mujoco", "dm-control", "hydra-core", "numpy")
_REPO = Path(__file__).resolve().parents[1]


def atomic_write(path: str | Path, write: Callable[[IO[bytes]], None]) -> Path:
    """Call ``write(file)`` on a temporary file beside ``path``, fsync, then rename it into place."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def atomic_write_text(path: str | Path, text: str) -> Path:
    return atomic_write(path, lambda f: f.write(text.encode()))


def package_versions() -> dict[str, str]:
    out = {}
    for name in _PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def git_state(repo: Path = _REPO) -> dict[str, Any]:
    """``{"commit": sha, "dirty": bool}`` of the checkout tensorsyn runs from; nulls outside git."""
    def git(*args: str) -> str:
        return subprocess.run(["git", "-C", str(repo), *args], capture_output=True, text=True, check=True,
                              timeout=10).stdout.strip()
    try:
        return {"commit": git("rev-parse", "HEAD"), "dirty": bool(git("status", "--porcelain", "--untracked-files=no"))}
    except (OSError, subprocess.SubprocessError):
        return {"commit": None, "dirty": None}


def _hydra_job() -> dict[str, Any]:
    """The Hydra job's name, overrides and sweep dir, or empty when not inside a Hydra job."""
    from hydra.core.hydra_config import HydraConfig

    if not HydraConfig.initialized():
        return {}
    hc = HydraConfig.get()
    sweep = hc.sweep.dir if hc.mode is not None and hc.mode.name == "MULTIRUN" else None
    return {"output_dir": hc.runtime.output_dir, "job_name": hc.job.name, "overrides": list(hc.overrides.task),
            "sweep_dir": sweep, "job_num": hc.job.get("num")}


def write_run_record(run_dir: str | Path, cfg: DictConfig, data_manifest: dict | None, metrics: dict[str, Any] | None,
                     *, status: str = "ok", error: str | None = None, extra: dict | None = None) -> Path:
    """``run.json`` in ``run_dir`` (see the module docstring for its fields)."""
    record = {
        "status": status,
        **({"error": error} if error is not None else {}),
        "seed": cfg.get("seed"),
        "overrides": _hydra_job().get("overrides", []),
        "config": OmegaConf.to_container(cfg, resolve=True),
        "data_manifest": data_manifest,
        "metrics": metrics,
        "git": git_state(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "packages": package_versions(),
        "render": headless.CHOICE,
        **(extra or {}),
    }
    return atomic_write_text(Path(run_dir) / RUN_RECORD, json.dumps(record, indent=2, default=str))


def finished_runs(sweep_dir: str | Path, marker: str) -> tuple[list[Path], list[Path]]:
    """The run dirs below ``sweep_dir`` that hold ``marker`` (a results file), split into finished ones
    and those whose ``run.json`` says the run failed (or is unreadable), so a report skips them and
    can say so. A dir without ``run.json`` (results written by hand or by an older tensorsyn) counts
    as finished."""
    ok, failed = [], []
    for run_dir in sorted({p.parent for p in Path(sweep_dir).rglob(marker)}):
        record = run_dir / RUN_RECORD
        try:
            status = json.loads(record.read_text()).get("status", "ok") if record.exists() else "ok"
        except (OSError, json.JSONDecodeError):
            status = "unreadable"
        (ok if status == "ok" else failed).append(run_dir)
    return ok, failed


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)


@dataclass
class Run:
    """One job's run dir, logger and seed; :meth:`finish` writes its record (see :func:`start_run`)."""

    cfg: DictConfig
    name: str
    dir: Path
    logger: Logger | None
    seed: int | None
    started: float = field(default_factory=time.time)
    metrics: dict[str, Any] | None = None
    manifest: dict | None = None

    def finish(self, metrics: dict[str, Any], manifest: dict | None = None) -> None:
        """Log the numeric metrics as ``<name>/<metric>`` scalars, close the logger (one dashboard run per
        job), then write ``metrics.json`` and ``run.json`` with status ``ok``. Draw figures after this."""
        self.metrics, self.manifest = metrics, manifest
        if self.logger is not None:
            for key, value in _scalars(metrics):
                self.logger.log_scalar(f"{self.name}/{key}", value)
            self.close_logger()
        atomic_write_text(self.dir / METRICS, json.dumps(metrics, indent=2, default=str))
        self._record("ok")

    def close_logger(self) -> None:
        if self.logger is not None:
            self.logger.close()
            self.logger = None

    def _record(self, status: str, error: str | None = None, **extra: Any) -> Path:
        extra = {**extra, "name": self.name, "started": time.strftime("%Y-%m-%dT%H:%M:%S", time.localtime(self.started)),
                 "seconds": round(time.time() - self.started, 3)}
        return write_run_record(self.dir, self.cfg, self.manifest, self.metrics, status=status, error=error, extra=extra)


def _scalars(metrics: dict[str, Any], prefix: str = "") -> Iterator[tuple[str, float]]:
    """The numeric leaves of a nested metrics dict as ``("a/b", value)``; bools and strings are skipped."""
    for key, value in metrics.items():
        if isinstance(value, dict):
            yield from _scalars(value, f"{prefix}{key}/")
        elif isinstance(value, (int, float)) and not isinstance(value, bool) and np.isfinite(value):
            yield f"{prefix}{key}", float(value)


@contextlib.contextmanager
def start_run(cfg: DictConfig, name: str, run_dir: str | Path | None = None) -> Iterator[Run]:
    """Open a run: its dir (Hydra's output dir unless ``run_dir`` is given), seeds from ``cfg.seed``,
    the ``cfg.logger`` logger (if the config has one) as one dashboard run named after the job's
    overrides. On an exception, ``run.json`` gets ``status: failed`` and the error, then it re-raises."""
    from tensorsyn.logging import build_logger, job_identity

    job = _hydra_job()
    path = Path(run_dir if run_dir is not None else job.get("output_dir") or ".")
    path.mkdir(parents=True, exist_ok=True)
    seed = cfg.get("seed")
    if seed is not None:
        seed_everything(int(seed))
    headless.quiet_noise()  # Hydra's logging set-up may have reset the levels
    log.info("rendering: %s", headless.CHOICE)
    logger = None
    if cfg.get("logger") is not None:
        logger = build_logger(cfg.logger, path, name, job=job_identity(cfg, name, job))
    run = Run(cfg, name, path, logger, seed)
    try:
        yield run
    except BaseException as e:
        run.close_logger()
        run._record("failed", error=f"{type(e).__name__}: {e}", traceback=traceback.format_exc(limit=-4))
        raise
    else:
        if run.metrics is None:  # a with-block that never called finish() did not finish
            run.close_logger()
            run._record("failed", error="the run ended without run.finish(metrics)")
