"""Retargeting (thesis 6.1.1) on hand-written keypoints: known bone angles -> known joint angles."""

import math

import numpy as np
import pytest
import torch
from hydra.utils import instantiate
from omegaconf import OmegaConf

from tensorsyn.data.demonstrations import hand_keypoints
from tensorsyn.hands.retarget import Retargeter, bone_angle
from tests.conftest import CONF


@pytest.fixture(scope="module")
def retarget(shadow):
    return instantiate(OmegaConf.load(CONF / "retarget/shadow.yaml"), _partial_=True)(hand=shadow)


KNUCKLES = (0.025, 0.005, -0.013, -0.03)


def flat_hand() -> torch.Tensor:
    """Every finger straight on the line from the wrist (origin) through its knuckle; palm faces -y."""
    kp = torch.zeros(21, 3, dtype=torch.float64)
    kp[1:5] = torch.tensor([[0.02, 0, 0.02], [0.04, 0, 0.04], [0.06, 0, 0.06], [0.08, 0, 0.08]])
    for f, x in enumerate(KNUCKLES):
        d = torch.tensor([x, 0.0, 0.09], dtype=torch.float64)
        for k in range(4):
            kp[5 + 4 * f + k] = d * (1 + 0.3 * k)
    return kp


def bend(kp: torch.Tensor, joint: int, angle: float) -> torch.Tensor:
    """Flex the finger at keypoint ``joint`` by ``angle`` towards the palm (-y), Rodrigues about the
    axis normal to the finger's plane."""
    kp = kp.clone()
    finger = (joint - 5) // 4
    d = torch.tensor([KNUCKLES[finger], 0.0, 0.09], dtype=torch.float64)
    axis = torch.linalg.cross(d, torch.tensor([0.0, -1.0, 0.0], dtype=torch.float64))
    axis = axis / axis.norm()
    k = torch.tensor([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    rot = torch.eye(3, dtype=torch.float64) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k
    end = 5 + 4 * finger + 4
    pivot = kp[joint].clone()
    kp[joint + 1:end] = (kp[joint + 1:end] - pivot) @ rot.T + pivot
    return kp


def test_bone_angle_right_angle():
    kp = torch.tensor([[0.0, 0, 0], [1.0, 0, 0], [1.0, 1.0, 0]])
    theta = bone_angle(kp, torch.tensor([[0, 1]]), torch.tensor([[1, 2]]))
    assert theta.item() == pytest.approx(math.pi / 2)


def test_flat_hand_gives_open_fingers(retarget, shadow):
    q = retarget(flat_hand())
    for name in ("FFJ2", "FFJ1", "MFJ2", "MFJ1", "RFJ2", "RFJ1", "LFJ2", "LFJ1"):
        assert q[shadow.joint_index(f"robot0:{name}")].item() == pytest.approx(0.0, abs=1e-5)


def test_bent_index_maps_onto_the_joint_range(retarget, shadow):
    j2, j1, j0 = (shadow.joint_index(f"robot0:FFJ{k}") for k in (2, 1, 0))
    half = retarget(bend(flat_hand(), 5, math.pi / 4))           # MCP bent 45 deg
    assert half[j2].item() == pytest.approx(1.571 / 2, abs=2e-3)
    assert half[j1].item() == pytest.approx(0.0, abs=1e-5)       # the PIP stays straight
    both = retarget(bend(bend(flat_hand(), 5, math.pi / 2), 6, math.pi / 3))
    assert both[j2].item() == pytest.approx(1.571, abs=2e-3)
    assert both[j1].item() == pytest.approx(1.571 * 2 / 3, abs=2e-3)
    assert both[j0].item() == pytest.approx(1.1418 * both[j1].item(), rel=1e-5)  # coupled DIP
    other = shadow.joint_index("robot0:MFJ2")
    assert both[other].item() == pytest.approx(0.0, abs=1e-5)


def test_clipped_into_limits_and_batched(retarget, shadow):
    over = bend(flat_hand(), 5, 2.5)   # beyond the human range: clipped to the joint's upper limit
    batch = torch.stack([flat_hand(), over])[None].expand(3, 2, 21, 3)
    q = retarget(batch)
    assert q.shape == (3, 2, shadow.n_joints)
    assert q[0, 1, shadow.joint_index("robot0:FFJ2")].item() == pytest.approx(1.571, abs=1e-3)
    assert torch.equal(q[0], q[2])


def test_demonstration_skeleton_round_trip(retarget, shadow):
    """The generator's flexions are read back exactly (zero abduction), scaled onto [0, 1.571]."""
    flex = np.array([[0.3, 0.6, 0.2], [0.5, 0.9, 0.3], [0.7, 1.1, 0.4], [1.0, 0.4, 0.5]])
    kp = torch.as_tensor(hand_keypoints(flex, np.zeros(4), np.array([0.6, 0.5, 0.3, 0.4])), dtype=torch.float64)
    q = retarget(kp)
    for f, name in enumerate(("FF", "MF", "RF", "LF")):
        assert q[shadow.joint_index(f"robot0:{name}J2")].item() == pytest.approx(flex[f, 0], abs=1e-6)
        assert q[shadow.joint_index(f"robot0:{name}J1")].item() == pytest.approx(flex[f, 1], abs=1e-6)


def test_bad_mappings_are_named(shadow):
    with pytest.raises(ValueError, match="robot0:NOPE"):
        Retargeter(shadow, [{"joint": "robot0:NOPE", "u": [0, 1], "v": [1, 2], "human": [0, 1]}])
    with pytest.raises(ValueError, match="keypoint pairs"):
        Retargeter(shadow, [{"joint": "robot0:FFJ2", "u": [0, 30], "v": [1, 2], "human": [0, 1]}])
    with pytest.raises(ValueError, match="increasing"):
        Retargeter(shadow, [{"joint": "robot0:FFJ2", "u": [0, 5], "v": [5, 6], "human": [1, 0]}])



@pytest.mark.parametrize("name", sorted(p.stem for p in (CONF / "hand").glob("*.yaml")))
def test_every_hand_has_a_retarget_map(name):
    """`tog.py hand=<name>` needs conf/retarget/<name>.yaml; bending the human index MCP moves the
    robot joints read from index bones (keypoints 5-8) and the joints coupled to them, nothing else."""
    hand = instantiate(OmegaConf.load(CONF / f"hand/{name}.yaml"))
    cfg = OmegaConf.load(CONF / f"retarget/{name}.yaml")
    retarget = instantiate(cfg, _partial_=True)(hand=hand)
    flat, bent = retarget(flat_hand()), retarget(bend(flat_hand(), 5, math.pi / 4))
    moved = {hand.joints[i] for i in torch.nonzero((bent - flat).abs() > 1e-3).flatten().tolist()}
    index = {m.joint for m in cfg.mappings if {*m.u, *m.v} & {6, 7, 8}}
    assert moved - set(dict(hand.coupled)), f"{name}: bending the index MCP moved no joint"
    assert moved - set(dict(hand.coupled)) <= index, f"{name}: bending the index MCP moved {sorted(moved)}"
