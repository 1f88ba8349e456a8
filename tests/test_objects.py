"""Object masses from geometry and density (conf/objects/*.yaml)."""

import math
from pathlib import Path

import hydra
import pytest
from omegaconf import OmegaConf

from tensorsyn.objects import ObjectSpec

CONF = Path(__file__).resolve().parents[1] / "conf" / "objects"


def test_solid_and_hollow_masses_follow_volume_and_density():
    ball = ObjectSpec("b", "sphere", [0.03], density=1000)
    assert ball.mass == pytest.approx(1000 * 4 / 3 * math.pi * 0.03 ** 3)
    shell = ObjectSpec("s", "box", [0.01, 0.02, 0.03], density=1000, interior="hollow", wall=0.002)
    assert shell.mass == pytest.approx(1000 * (0.02 * 0.04 * 0.06 - 0.016 * 0.036 * 0.056))
    tube = ObjectSpec("c", "cylinder", [0.01, 0.05], density=1000, interior="hollow", wall=0.001)
    assert tube.mass == pytest.approx(1000 * math.pi * (0.01 ** 2 * 0.1 - 0.009 ** 2 * 0.098))
    assert ObjectSpec("m", "sphere", [0.03], mass=0.2, density=1000).mass == 0.2  # a measured mass wins


@pytest.mark.parametrize("bad", [{}, {"density": 1000, "interior": "hollow"}, {"density": 1000, "interior": "foam"},
                                 {"density": 1000, "interior": "hollow", "wall": 0.05}])
def test_missing_or_bad_density_is_named(bad):
    with pytest.raises(ValueError, match="object 'x'"):
        ObjectSpec("x", "sphere", [0.02], **bad)


def test_thesis_objects_weigh_like_real_objects():
    objects = hydra.utils.instantiate(OmegaConf.load(CONF / "thesis.yaml"))
    masses = {o.name: o.mass for o in objects}
    assert all(0.003 < m < 0.3 for m in masses.values()), masses
    assert masses["ball_large"] > masses["ball_medium"] > masses["ball_small"]
    household = hydra.utils.instantiate(OmegaConf.load(CONF / "household.yaml"))
    assert household["mustard_bottle"].mass == 0.38  # chapter 4's props keep their measured masses
