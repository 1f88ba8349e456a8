"""What every run leaves in its Hydra run dir besides Hydra's own ``.hydra/`` (composed config).

The run preamble every launcher uses::

    with start_run(cfg, name="synergy") as run:    # run.dir, run.logger, run.seed; seeds random/numpy/torch
        ...
        run.finish(metrics, manifest)               # metrics.json + run.json status=ok, logger closed
        ...figures...                               # after the record: a crash here keeps the metrics

``run.json``: status (``running`` from the start, then ``ok`` | ``failed`` with the error), the seed,
the composed config and the job's overrides, the data manifest, the metrics, git commit and dirty
flag, Python, numpy and package versions, the GL backend. A run that raises, before or after :meth:`Run.finish`, is recorded as
``failed``; one killed outright stays ``running``; a rerun into a folder that holds a finished run
first marks it ``running`` and renames the old ``metrics.json`` / ``model.pt`` to ``*.previous``, so a
folder never looks like a finished run when it is not. Every file is written atomically, readable as
the umask allows (a lab's group), so a crash never leaves a half-written record. JSON is strict: a
NaN or infinite metric is written as ``null`` and named, with why, under ``"nulls"``.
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

class NoResult(RuntimeError):
    """A run finished but has nothing to report (every episode or execution was invalid): its metrics
    are kept, ``run.json`` says ``failed`` with this message, and the launcher exits non-zero."""


RUN_RECORD = "run.json"
METRICS = "metrics.json"
RUNNING, OK, FAILED = "running", "ok", "failed"
STALE_ON_RERUN = (METRICS, "model.pt")  # a previous run's results in a reused dir; model.pt: synergy._io.CHECKPOINT_NAME
NULLS = "nulls"  # key of the {"a/b": reason} map of the values written as null
_PACKAGES = ("tensorsyn", "torch", "torchrl", "tensordict", "mujoco", "dm-control", "hydra-core", "numpy")
_REPO = Path(__file__).resolve().parents[1]


def _umask() -> int:
    """The process umask, read from /proc where possible (setting it to read it is racy with threads)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except OSError:
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def atomic_write(path: str | Path, write: Callable[[IO[bytes]], None]) -> Path:
    """Call ``write(file)`` on a temporary file beside ``path``, fsync, then rename it into place, with
    the mode a plain ``open`` would give (``0o666 & ~umask``; mkstemp's own 0600 hides runs from a group)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fchmod(f.fileno(), 0o666 & ~_umask())
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def atomic_write_text(path: str | Path, text: str) -> Path:
    return atomic_write(path, lambda f: f.write(text.encode()))


def _finite(value: Any, where: str, nulls: dict[str, str]) -> Any:
    """``value`` with every NaN / infinite float (also numpy and 0-d tensors) replaced by None; each
    one's key path and reason go into ``nulls``."""
    if isinstance(value, (np.generic, torch.Tensor)) and getattr(value, "ndim", 0) == 0:
        value = value.item()
    if isinstance(value, float) and not np.isfinite(value):
        nulls[where] = ("NaN: undefined for this run (e.g. a rate or mean over no cases)" if np.isnan(value)
                        else f"{value}: not representable in JSON")
        return None
    if isinstance(value, dict):
        return {k: _finite(v, f"{where}/{k}" if where else str(k), nulls) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v, f"{where}/{i}" if where else str(i), nulls) for i, v in enumerate(value)]
    return value


def json_text(obj: Any) -> str:
    """Strict JSON (``allow_nan=False``) of ``obj``: non-finite numbers become ``null``, and a dict gets a
    ``"nulls": {"a/b": reason}`` entry naming them, so every JSON parser reads the file."""
    nulls: dict[str, str] = {}
    clean = _finite(obj, "", nulls)
    if nulls and isinstance(clean, dict):
        clean[NULLS] = {**clean.get(NULLS, {}), **nulls}
    return json.dumps(clean, indent=2, default=str, allow_nan=False)


def read_json(path: str | Path) -> Any:
    """The parsed JSON file at ``path``; a truncated or corrupt file is a ValueError naming it."""
    path = Path(path)
    try:
        return json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise ValueError(f"{path}: not valid JSON ({e}); the file is truncated or corrupt") from None


def read_metrics(path: str | Path) -> dict[str, Any]:
    """A ``metrics.json`` (``path`` or its run dir) with the values listed under ``"nulls"`` back as NaN,
    so a report computes with them as before."""
    path = Path(path)
    metrics = read_json(path / METRICS if path.is_dir() else path)
    for key in metrics.pop(NULLS, {}):
        *parents, leaf = key.split("/")
        node = metrics
        try:
            for part in parents:
                node = node[int(part)] if isinstance(node, list) else node[part]
            node[int(leaf) if isinstance(node, list) else leaf] = float("nan")
        except (KeyError, IndexError, TypeError, ValueError):  # a key with "/" in its name: stays None
            continue
    return metrics


def package_versions() -> dict[str, str]:
    out = {}
    for name in _PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def git_state(repo: Path = _REPO) -> dict[str, Any]:
    """``{"commit": sha, "dirty": bool}`` of the checkout tensorsyn runs from; nulls outside git (an installed
    tensorsyn, whose site-packages may lie inside some other repository, has no checkout)."""
    def git(*args: str) -> str:
        return subprocess.run(["git", "-C", str(repo), *args], capture_output=True, text=True, check=True,
                              timeout=10).stdout.strip()
    if not (repo / ".git").exists():
        return {"commit": None, "dirty": None}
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
    return atomic_write_text(Path(run_dir) / RUN_RECORD, json_text(record))


@dataclass(frozen=True)
class SkippedRun:
    """A run dir a report did not count, and why."""

    dir: Path
    reason: str


def _not_finished(run_dir: Path, marker: str) -> str | None:
    """Why ``run_dir`` does not count as a finished run with results file ``marker``, or None. A dir without
    ``run.json`` (results written by hand or by an older tensorsyn) counts as finished."""
    record = run_dir / RUN_RECORD
    if record.exists():
        try:
            fields = read_json(record)
            status = fields.get("status", OK)
        except (OSError, ValueError, AttributeError) as e:
            return f"{RUN_RECORD} unreadable: {e}"
        if status == RUNNING:
            return f"{RUN_RECORD} status {RUNNING}: killed, or still running"
        if status != OK:
            return f"{RUN_RECORD} status {status}" + (f": {fields['error']}" if fields.get("error") else "")
    if not (run_dir / marker).is_file():
        return f"no {marker}"
    return None


def finished_runs(sweep_dir: str | Path, marker: str) -> tuple[list[Path], list[SkippedRun]]:
    """The run dirs below ``sweep_dir`` (those holding ``marker``, a results file, or a ``run.json``), split
    into finished ones and the skipped ones with why (status running, i.e. killed; failed; unreadable
    record; no ``marker``), so a report counts only finished runs and names every other one
    (:func:`skipped_note`)."""
    root = Path(sweep_dir)
    ok, skipped = [], []
    for run_dir in sorted({p.parent for p in root.rglob(marker)} | {p.parent for p in root.rglob(RUN_RECORD)}):
        reason = _not_finished(run_dir, marker)
        if reason is None:
            ok.append(run_dir)
        else:
            skipped.append(SkippedRun(run_dir, reason))
    return ok, skipped


def skipped_note(skipped: list[SkippedRun], root: str | Path, logger: logging.Logger | None = None) -> str:
    """One line naming every skipped run and why (dirs relative to ``root``), logged as a warning on
    ``logger`` and returned for the report's page; empty when none was skipped."""
    if not skipped:
        return ""
    def name(d: Path) -> str:
        return str(d.relative_to(root)) if d.is_relative_to(root) else str(d)
    note = f"Skipped {len(skipped)} run(s) under {root}: " + "; ".join(f"`{name(s.dir)}` ({s.reason})" for s in skipped)
    (logger or log).warning("%s", note)
    return note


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
        atomic_write_text(self.dir / METRICS, json_text(metrics))
        self._record(OK)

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
    overrides. ``run.json`` says ``status: running`` from the start (a killed run keeps it); on an exception
    it gets ``status: failed`` and the error, then it re-raises. Logs the run dir first and prints it last."""
    from tensorsyn.logging import build_logger, job_identity

    job = _hydra_job()
    path = Path(run_dir if run_dir is not None else job.get("output_dir") or ".")
    path.mkdir(parents=True, exist_ok=True)
    seed = cfg.get("seed")
    if seed is not None:
        seed_everything(int(seed))
    headless.quiet_noise()  # Hydra's logging set-up may have reset the levels
    log.info("run dir: %s", path)
    log.info("rendering: %s", headless.CHOICE)
    run = Run(cfg, name, path, None, seed)
    _retire_previous(path)
    run._record(RUNNING)
    try:
        if cfg.get("logger") is not None:
            run.logger = build_logger(cfg.logger, path, name, job=job_identity(cfg, name, job))
        yield run
    except BaseException as e:
        run.close_logger()
        run._record(FAILED, error=f"{type(e).__name__}: {e}", traceback=traceback.format_exc(limit=-4))
        raise
    else:
        if run.metrics is None:  # a with-block that never called finish() did not finish
            run.close_logger()
            run._record(FAILED, error="the run ended without run.finish(metrics)")
    finally:
        print(f"run dir: {path}")  # every launcher says where its run went, finished or not


def _retire_previous(run_dir: Path) -> None:
    """Rename a previous run's results in ``run_dir`` (:data:`STALE_ON_RERUN`) to ``<name>.previous``, so
    a rerun killed before it writes its own never shows the old ones as its results."""
    for name in STALE_ON_RERUN:
        old = run_dir / name
        if old.is_file():
            os.replace(old, old.with_name(f"{name}.previous"))
            log.info("run dir held a previous run's %s: renamed to %s.previous", name, name)
