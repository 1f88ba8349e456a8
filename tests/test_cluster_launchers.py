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
