"""Resolve ``pkg://<package>/<path>`` references to files inside installed packages.

Hand MJCFs ship inside Python wheels (gymnasium-robotics); configs name them this way so a config
never holds a machine-specific absolute path and nothing is downloaded.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

PKG_SCHEME = "pkg://"


def resolve_path(ref: str | Path) -> Path:
    """Return the filesystem path for a plain path or a ``pkg://package/relative/path`` reference."""
    ref = str(ref)
    if not ref.startswith(PKG_SCHEME):
        return Path(ref).expanduser()
    package, _, rel = ref[len(PKG_SCHEME):].partition("/")
    spec = importlib.util.find_spec(package)
    if spec is None or not spec.submodule_search_locations:
        raise FileNotFoundError(f"{ref}: Python package {package!r} is not installed")
    path = Path(list(spec.submodule_search_locations)[0]) / rel
    if not path.exists():
        raise FileNotFoundError(f"{ref}: {path} does not exist")
    return path
