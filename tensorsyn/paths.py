"""Resolve ``pkg://<package>/<path>`` references to files inside installed packages, and find the
config tree.

Hand MJCFs ship inside Python wheels (gymnasium-robotics); configs name them this way so a config
never holds a machine-specific absolute path and nothing is downloaded.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

PKG_SCHEME = "pkg://"
CONF_PACKAGE = "tensorsyn_conf"  # conf/ as installed by `pip install .` (pyproject.toml package-dir)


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


def conf_dir() -> Path:
    """The Hydra config tree: ``conf/`` beside ``tensorsyn/`` in a checkout (an editable install too),
    else the copy a wheel installed as package ``tensorsyn_conf``."""
    root = Path(__file__).resolve().parents[1]
    checkout = root / "conf"
    if checkout.is_dir() and (root / "pyproject.toml").is_file():  # not some other package's site-packages/conf
        return checkout
    try:
        return resolve_path(f"{PKG_SCHEME}{CONF_PACKAGE}/")
    except FileNotFoundError:
        raise FileNotFoundError(f"no config tree: neither {checkout} (a checkout) nor package {CONF_PACKAGE!r} "
                                f"(`pip install .`) exists") from None
