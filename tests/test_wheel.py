"""A non-editable install runs the launchers: the wheel carries the config tree (as package
``tensorsyn_conf``), the launchers, ``tasks`` and the bundled datasets, and a launcher run from the
unpacked wheel, without the checkout on its path, composes its config from the installed copy."""

from __future__ import annotations

import configparser
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = ("pyproject.toml", "README.md", "conf", "tensorsyn", "tasks", "launchers")
LAUNCHERS = sorted(p.stem for p in (ROOT / "launchers").glob("*.py") if p.stem != "__init__")


def _files(folder: str, pattern: str) -> set[str]:
    return {p.relative_to(ROOT).as_posix() for p in (ROOT / folder).rglob(pattern)
            if p.is_file() and "__pycache__" not in p.parts}


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """Built offline from a copy of the sources (a build in place would leave build/ in the checkout)."""
    tmp = tmp_path_factory.mktemp("wheel")
    (tmp / "src").mkdir()
    for name in SOURCES:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, tmp / "src" / name, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(src, tmp / "src" / name)
    out = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--no-index",
                          "-q", str(tmp / "src"), "-w", str(tmp / "dist")], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    (path,) = (tmp / "dist").glob("tensorsyn-*.whl")
    return path


def test_wheel_carries_configs_launchers_tasks_and_datasets(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    expected = ({"tensorsyn_conf/" + f.removeprefix("conf/") for f in _files("conf", "*.yaml")}
                | _files("launchers", "*.py") | _files("tasks", "*.py") | _files("tensorsyn", "*.py")
                | _files("tensorsyn/assets", "*"))
    assert any(n.startswith("tensorsyn/assets/datasets/shadow_precision/") for n in expected)
    assert not expected - names, f"missing from the wheel: {sorted(expected - names)}"
    assert not {n for n in names if n.startswith("tensorsyn_conf/") and not n.endswith(".yaml")}


def test_wheel_declares_a_command_per_launcher(wheel):
    with zipfile.ZipFile(wheel) as z:
        entry = next(n for n in z.namelist() if n.endswith(".dist-info/entry_points.txt"))
        ini = configparser.ConfigParser()
        ini.read_string(z.read(entry).decode())
    assert dict(ini["console_scripts"]) == {f"tensorsyn-{n}": f"launchers.{n}:main" for n in LAUNCHERS}


def test_installed_launcher_composes_from_the_installed_tree(wheel, tmp_path):
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    (site / "conf").mkdir()  # another distribution's top-level conf/ in site-packages is not ours
    (site / "conf" / "synergy.yaml").write_text("defaults: []\n")
    env = {**os.environ, "PYTHONPATH": str(site), "MUJOCO_GL": "osmesa", "WANDB_MODE": "offline"}

    def run(*args: str) -> str:
        out = subprocess.run([sys.executable, "-P", *args], cwd=tmp_path, env=env, capture_output=True, text=True,
                             timeout=120)
        assert out.returncode == 0, out.stdout + out.stderr
        return out.stdout

    origin = run("-c", "import launchers, tasks, tensorsyn, tensorsyn.cli as c; "
                       "print(tensorsyn.__file__, tasks.__file__, launchers.__file__, c.CONF)").split()
    assert all(Path(p).is_relative_to(site) for p in origin), origin
    assert Path(origin[-1]) == site / "tensorsyn_conf"  # the tree Hydra composes from
    assert "latent_dim:" in run("-m", "launchers.synergy", "--cfg", "job", "model=vae")
    summary = run("-m", "launchers.datagen", "use_bundled=true", "progress=false", f"hydra.run.dir={tmp_path / 'run'}")
    assert "thesis Table 3.1" in summary and (tmp_path / "run" / "run.json").is_file()
