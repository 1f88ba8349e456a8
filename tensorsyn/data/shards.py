"""Resumable work in shards: a folder of shard files plus ``manifest.json`` (identity + checksums).

``manifest.json`` holds the run's identity (what is being generated: seeds, sizes, configs; never
thread counts, which do not change the results) and, per finished shard, its sha256 and size. A
shard counts as done only when its file exists and matches the checksum recorded for it, so a
truncated or bit-flipped file is found at resume and at merge, named in one warning line and
regenerated (shards are seeded by name, so the regenerated one is identical). Shard files are
written atomically; the manifest is updated under a file lock, so jobs of a multirun can fill the
same folder concurrently.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import io
import json
import logging
from pathlib import Path
from typing import Any, Iterator

import torch

from tensorsyn.runs import atomic_write, atomic_write_text, read_json

log = logging.getLogger(__name__)

MANIFEST = "manifest.json"
SHARDS = "shards"
RUN_INDEPENDENT = frozenset({"nthread"})  # config keys that change speed, never results


def run_identity(value: Any) -> Any:
    """``value`` as plain JSON (tuples as lists) without the :data:`RUN_INDEPENDENT` keys, so two runs
    that would produce the same shards have equal identities."""
    if isinstance(value, dict) or hasattr(value, "items") and not isinstance(value, (str, bytes)):
        return {str(k): run_identity(v) for k, v in value.items() if k not in RUN_INDEPENDENT}
    if isinstance(value, (list, tuple)) or hasattr(value, "__iter__") and not isinstance(value, (str, bytes)):
        return [run_identity(v) for v in value]
    return value


def sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def identity_dir(root: str | Path, identity: dict, label: str) -> Path:
    """``<root>/<label>_<hash of identity>``: the one folder of a run identity, found again by a rerun
    (to resume) or by a later stage (to reuse the data)."""
    digest = hashlib.sha256(json.dumps(run_identity(identity), sort_keys=True).encode()).hexdigest()[:10]
    return Path(root) / f"{label}_{digest}"


class ShardDir:
    """Shard files ``<dir>/shards/<name>.pt`` of one run identity, with checksums in ``manifest.json``.

    ``identity=None`` opens an existing folder (for merging); otherwise the folder is created, or
    reopened only if its stored identity equals ``identity`` (a different config refuses to mix)."""

    def __init__(self, directory: str | Path, identity: dict | None = None):
        self.dir = Path(directory)
        path = self.dir / MANIFEST
        if identity is None:
            if not path.is_file():
                raise FileNotFoundError(f"{self.dir}: no {MANIFEST}; not a shard folder")
            self.identity = self._read()["run"]
            return
        self.identity = run_identity(identity)
        (self.dir / SHARDS).mkdir(parents=True, exist_ok=True)
        with self._locked():
            if path.is_file():
                stored = self._read()["run"]
                if stored != self.identity:
                    diff = sorted(k for k in set(stored) | set(self.identity) if stored.get(k) != self.identity.get(k))
                    raise ValueError(f"{path}: written by a different run (differs in {diff}); use a fresh folder")
            else:
                atomic_write_text(path, json.dumps({"run": self.identity, "shards": {}}, indent=2, sort_keys=True))

    def _read(self) -> dict:
        return read_json(self.dir / MANIFEST)

    @contextlib.contextmanager
    def _locked(self) -> Iterator[None]:
        with open(self.dir / ".manifest.lock", "a") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)
            try:
                yield
            finally:
                fcntl.flock(lock, fcntl.LOCK_UN)

    def path(self, name: str) -> Path:
        return self.dir / SHARDS / f"{name}.pt"

    def checksums(self) -> dict[str, dict]:
        return self._read().get("shards", {})

    def problem(self, name: str, recorded: dict | None = None) -> str | None:
        """Why shard ``name`` is not usable (missing, unrecorded, truncated, checksum mismatch), or None."""
        path = self.path(name)
        recorded = recorded if recorded is not None else self.checksums().get(name)
        if not path.is_file():
            return "missing"
        if recorded is None:
            return "not recorded in the manifest (interrupted before it was recorded)"
        size = path.stat().st_size
        if size != recorded["bytes"]:
            return f"truncated or extended ({size} bytes, manifest: {recorded['bytes']})"
        if sha256(path) != recorded["sha256"]:
            return "corrupted (sha256 differs from the manifest)"
        return None

    def done(self, names: list[str]) -> set[str]:
        """The shards of ``names`` that are complete and intact; a damaged one is named in a warning."""
        recorded, out = self.checksums(), set()
        for name in names:
            problem = self.problem(name, recorded.get(name))
            if problem is None:
                out.add(name)
            elif problem != "missing":
                log.warning("shard %s: %s; regenerating it", self.path(name), problem)
        return out

    def write(self, name: str, data: dict) -> None:
        """Save ``data`` (tensors, numbers, strings, nested dicts/lists) as shard ``name`` and record it."""
        buf = io.BytesIO()
        torch.save(data, buf)
        blob = buf.getvalue()
        atomic_write(self.path(name), lambda f: f.write(blob))
        with self._locked():
            manifest = self._read()
            manifest.setdefault("shards", {})[name] = {"sha256": hashlib.sha256(blob).hexdigest(), "bytes": len(blob)}
            atomic_write_text(self.dir / MANIFEST, json.dumps(manifest, indent=2, sort_keys=True))

    def load(self, name: str) -> dict:
        """Shard ``name`` after checking it against the manifest; a damaged one raises naming the file."""
        problem = self.problem(name)
        if problem is not None:
            from tensorsyn.data.store import DatasetError

            raise DatasetError(f"shard {self.path(name)}: {problem}")
        return torch.load(self.path(name), weights_only=True)
