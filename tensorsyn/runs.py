"""What every run leaves in its Hydra run dir besides Hydra's own ``.hydra/`` (composed config).

``run.json``: the seed, the data manifest (and its fingerprint), the final metrics, package
versions. Written atomically, so a crashed run never leaves a half-written record.
"""

from __future__ import annotations

import json
import os
import tempfile
from importlib import metadata
from pathlib import Path
from typing import IO, Any, Callable

from omegaconf import DictConfig, OmegaConf

RUN_RECORD = "run.json"
_PACKAGES = ("tensorsyn", "torch", "torchrl", "tensordict", "mujoco", "dm-control", "hydra-core")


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


def write_run_record(run_dir: str | Path, cfg: DictConfig, data_manifest: dict | None, metrics: dict[str, Any]) -> Path:
    """``run.json`` in ``run_dir``: seed, config, data manifest, metrics, package versions."""
    record = {
        "seed": cfg.get("seed"),
        "config": OmegaConf.to_container(cfg, resolve=True),
        "data_manifest": data_manifest,
        "metrics": metrics,
        "packages": package_versions(),
    }
    return atomic_write_text(Path(run_dir) / RUN_RECORD, json.dumps(record, indent=2, default=str))
