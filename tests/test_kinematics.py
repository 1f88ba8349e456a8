"""Torch forward kinematics agrees with MuJoCo's and the hand description behaves."""

import mujoco
import pytest
import torch

from tensorsyn.hands import HandKinematics, hand_model
from tests.conftest import assert_fingertips_match_mujoco, random_postures


def test_fingertips_match_mujoco(shadow):
    assert_fingertips_match_mujoco(shadow, random_postures(shadow, 64))


def test_contact_points_follow_their_bodies(shadow):
    """A contact point moves rigidly with its body: its distance to the body origin is constant."""
    fk = HandKinematics(shadow)
    q = random_postures(shadow, 16, seed=1)
    rot, pos = fk.body_frames(q)
    pts, normals = fk.points_from_frames(rot, pos)
    local = torch.tensor([p.pos for p in shadow.contact_points.values()], dtype=torch.float64)
    dist = (pts - pos[:, fk.point_body]).norm(dim=-1)
    torch.testing.assert_close(dist, local.norm(dim=-1).expand_as(dist))
    torch.testing.assert_close(normals.norm(dim=-1), torch.ones_like(dist))


def test_grasp_size_is_thumb_index_distance(shadow):
    fk = HandKinematics(shadow)
    q = random_postures(shadow, 8, seed=2)
    tips = fk.fingertips(q)
    names = list(shadow.fingertips)
    expected = (tips[:, names.index("th")] - tips[:, names.index("ff")]).norm(dim=-1)
    torch.testing.assert_close(fk.grasp_size(q), expected)


def test_coupling_sets_distal_from_middle_joint(shadow):
    q = torch.zeros(2, shadow.n_joints)
    q[:, shadow.joint_index("robot0:FFJ1")] = 0.5
    out = shadow.apply_coupling(q)
    assert out[0, shadow.joint_index("robot0:FFJ0")] == pytest.approx(0.5 * 1.1418)


_SHADOW_YAML = "conf/hand/shadow.yaml"


def _shadow_cfg(**changes):
    from omegaconf import OmegaConf

    cfg = OmegaConf.to_container(OmegaConf.load(_SHADOW_YAML))
    cfg.pop("_target_")
    cfg.update(changes)
    return cfg


@pytest.mark.parametrize("changes, message", [
    (dict(grasp_size_tips=["th", "xx"]), "unknown fingertip 'xx'"),
    (dict(palm_normal=[0, 0]), "palm_normal must be a non-zero 3-vector"),
    (dict(palm_normal=[0, 0, 0]), "palm_normal must be a non-zero 3-vector"),
    (dict(pads={"th": "th_pad", "ff": "ff_pad", "mf": "mf_pad", "rf": "rf_pad"}), "no entry for fingertip 'lf'"),
    (dict(pads={"th": "th_pad", "ff": "ff_pad", "mf": "mf_pad", "rf": "rf_pad", "lf": "nope"}), "pads.lf names unknown point 'nope'"),
    (dict(digits={"th": ["robot0:thdistal"], "ff": ["robot0:thdistal"]}), "more than one entry of `digits`"),
    (dict(digits={"th": []}), "digits.th lists no bodies"),
])
def test_invalid_hand_config_is_rejected_naming_the_field(changes, message):
    from tensorsyn.hands import HandSpec

    with pytest.raises(ValueError, match=f"hand 'shadow': .*{message}"):
        HandSpec(**_shadow_cfg(**changes))


def test_unknown_body_is_rejected_when_the_mjcf_compiles():
    from tensorsyn.hands import HandSpec

    hand = HandSpec(**_shadow_cfg(palm_body="robot0:nopalm"))
    with pytest.raises(ValueError, match=r"palm_body 'robot0:nopalm' not found"):
        hand_model(hand)
    cfg = _shadow_cfg()
    hand = HandSpec(**{**cfg, "digits": {**cfg["digits"], "th": ["robot0:nothumb"]}})
    with pytest.raises(ValueError, match=r"bodies \['robot0:nothumb'\]"):
        hand_model(hand)


def test_shadow_palm_and_digits(shadow):
    model = hand_model(shadow)
    assert shadow.palm_normal == (0.0, -1.0, 0.0)
    assert sum(len(b) for b in shadow.digits.values()) == 16
    assert all(shadow.contact_points[p].body in shadow.digits[t] for t, p in shadow.pads.items())
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, shadow.palm_body) >= 0
