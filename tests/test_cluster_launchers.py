"""The cluster launcher configs compose against the installed Hydra plugins (a sweep can be sent
to SLURM or a local process pool by one override)."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("launcher,target", [
    ("slurm", "SlurmLauncher"), ("cluster_dryrun", "LocalLauncher"), ("local_pool", "JoblibLauncher"),
])
def test_launcher_config_composes(launcher, target):
    out = subprocess.run([sys.executable, str(ROOT / "launchers" / "synergy.py"), f"hydra/launcher={launcher}",
                          "--cfg", "hydra", "-p", "hydra.launcher"], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert target in out.stdout


def test_multirun_without_a_sweep_dir_goes_to_the_default_one(tmp_path):
    """``-m`` with no ``hydra.sweep.dir`` resolves conf/hydra/output's default before any job runs
    (a ``${hydra:...}`` there stops every sweep with "HydraConfig was not set")."""
    import os

    env = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": "osmesa", "WANDB_MODE": "offline"}
    out = subprocess.run([sys.executable, str(ROOT / "launchers" / "synergy.py"), "-m", "model=pca", "model.latent_dim=1,2",
                          "figures=false", "progress=false", "smoothness_grids=[5]", "logger=csv"],
                         capture_output=True, text=True, cwd=tmp_path, env=env, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    jobs = sorted(p.name for p in tmp_path.glob("outputs/multirun/synergy/*/*") if p.is_dir())
    assert jobs == ["pca_d1", "pca_d2"]
