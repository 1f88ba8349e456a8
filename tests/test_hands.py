"""Any hand by one YAML: Adroit, iCub (converted from URDF) and a synthetic 3-finger hand built here.

The synthetic hand is written to a temporary directory (MJCF + config) with names no other hand
uses, so FK, grasp synthesis, physics verification, dataset storage and a synergy fit running on
it prove that no Shadow name or Shadow-sized vocabulary hides in the code.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
import torch
from hydra.utils import instantiate
from omegaconf import OmegaConf

from tensorsyn.data import load_dataset, save_dataset, schema
from tensorsyn.hands import HandSpec, hand_model
from tests.conftest import CONF, assert_fingertips_match_mujoco, random_postures


# ---- the synthetic hand -------------------------------------------------------------------------
# A palm box, two fingers on top (flexing towards -y, the palm side) and a thumb on the palm's front
# (swinging sideways about y, then flexing towards +y, against the fingers); each digit three
# hinges and three capsules.
_LINKS = (0.04, 0.03, 0.025)
_R = 0.008


def _digit(name: str, pos: str, axes: tuple[str, str, str], ranges: tuple[str, str, str]) -> str:
    xml, close = "", ""
    for k, length in enumerate(_LINKS):
        xml += (f'<body name="{name}{k}" pos="{pos if k == 0 else f"0 0 {_LINKS[k - 1]}"}">'
                f'<joint name="{name}_j{k}" axis="{axes[k]}" range="{ranges[k]}"/>'
                f'<geom name="{name}{k}_c" type="capsule" fromto="0 0 0 0 0 {length}" size="{_R}" contype="1" conaffinity="0"/>')
        close += "</body>"
    site = f'<site name="{name}_tipsite" pos="0 0 {_LINKS[-1] + _R}" size="0.002"/>'
    return xml + site + close


_FLEX = ("1 0 0",) * 3
_BEND = ("0 1.4",) * 3
SYNTH_MJCF = f"""<mujoco model="tri">
  <compiler angle="radian"/>
  <option timestep="0.002"/>
  <default><joint damping="0.1" armature="0.001"/><position kp="1" forcerange="-1 1"/></default>
  <worldbody>
    <body name="mount">
      <body name="base" pos="0 0 0">
        <inertial pos="0 0 0" mass="0.2" diaginertia="1e-4 1e-4 1e-4"/>
        <geom name="base_c" type="box" size="0.035 0.015 0.04" pos="0 -0.02 -0.04" contype="1" conaffinity="0"/>
        {_digit("alpha", "-0.018 0 0", _FLEX, _BEND)}
        {_digit("beta", "0.018 0 0", _FLEX, _BEND)}
        {_digit("gamma", "0 -0.075 0", ("0 1 0", "-1 0 0", "-1 0 0"), ("-0.6 0.6", "0 1.4", "0 1.4"))}
      </body>
    </body>
  </worldbody>
  <actuator>{"".join(f'<position name="act_{d}{k}" joint="{d}_j{k}" ctrlrange="{"-0.6 0.6" if (d, k) == ("gamma", 0) else "0 1.4"}"/>'
                     for d in ("alpha", "beta", "gamma") for k in range(3))}</actuator>
</mujoco>"""


def _pad(link: str, normal_sign: float) -> dict:
    return {"body": link, "geom": f"{link}_c", "pos": [0, normal_sign * _R, 0.6 * _LINKS[2]], "normal": [0, normal_sign, 0]}


_SLIGHTLY_BENT = {"gamma_j1": 0.3, "gamma_j2": 0.3, "alpha_j0": 0.3, "alpha_j1": 0.3, "alpha_j2": 0.3}


def synthetic_hand_config(mjcf: Path) -> dict:
    joints = [f"{d}_j{k}" for d in ("gamma", "alpha", "beta") for k in range(3)]
    return {
        "name": "tri", "mjcf": str(mjcf), "root_body": "mount", "frame_body": "mount", "joints": joints,
        "fingertips": {"g": "gamma_tipsite", "a": "alpha_tipsite", "b": "beta_tipsite"},
        "grasp_size_tips": ["g", "a"],
        "palm_body": "base", "palm_normal": [0, -1, 0],
        "digits": {d[0]: [f"{d}{k}" for k in range(3)] for d in ("gamma", "alpha", "beta")},
        "pads": {"g": "g_pad", "a": "a_pad", "b": "b_pad"},
        "points": {"g_pad": _pad("gamma2", 1.0), "a_pad": _pad("alpha2", -1.0), "b_pad": _pad("beta2", -1.0)},
        # Type names the thesis does not have: the vocabulary is the hand's.
        "grasp_types": {
            "two_jaw": {"contacts": {"g_pad": -1, "a_pad": 1}, "opposition": ["g_pad", "a_pad"],
                        "rest": {**_SLIGHTLY_BENT, "gamma_j0": -0.3, "beta_j0": 1.2, "beta_j1": 1.2}},
            "three_jaw": {"contacts": {"g_pad": -1, "a_pad": 1, "b_pad": 1}, "opposition": ["g_pad", "a_pad"],
                          "rest": {**_SLIGHTLY_BENT, "gamma_j0": 0.0, "beta_j0": 0.3, "beta_j1": 0.3, "beta_j2": 0.3}},
        },
    }


@pytest.fixture(scope="module")
def tri(tmp_path_factory):
    path = tmp_path_factory.mktemp("tri") / "tri.xml"
    path.write_text(SYNTH_MJCF)
    return HandSpec(**synthetic_hand_config(path))


@pytest.fixture(scope="module", params=["adroit", "icub"])
def shipped(request):
    return instantiate(OmegaConf.load(CONF / "hand" / f"{request.param}.yaml"))


def _fk_matches_mujoco(hand):
    assert_fingertips_match_mujoco(hand, hand.apply_coupling(random_postures(hand, 16)))


def _points_on_their_geoms(hand):
    """Each contact point lies on its collision geom's surface (within 1 mm) and its normal points out."""
    model = hand_model(hand)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    for name, p in hand.contact_points.items():
        g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, p.geom)
        assert g >= 0 and model.geom_bodyid[g] == mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, p.body), name
        b = model.geom_bodyid[g]
        rot = data.xmat[b].reshape(3, 3)
        point = data.xpos[b] + rot @ np.array(p.pos)
        normal = rot @ np.array(p.normal)
        # Distance of the point from the geom along the normal: a ray from 5 mm outside hits it at ~5 mm.
        dist = mujoco.mju_rayGeom(data.geom_xpos[g], data.geom_xmat[g], model.geom_size[g], point + 0.005 * normal,
                                  -normal, model.geom_type[g])
        assert abs(dist - 0.005) < 1e-3, (hand.name, name, dist)


def test_shipped_hands_fk_and_points(shipped):
    _fk_matches_mujoco(shipped)
    _points_on_their_geoms(shipped)
    assert len(shipped.grasp_type_names) == 8


def test_icub_coupled_joints_follow_their_drivers_in_physics():
    hand = instantiate(OmegaConf.load(CONF / "hand" / "icub.yaml"))
    model = hand_model(hand)
    assert model.nu == 7 and model.neq == 4  # the thesis' 7 controlled joints; 4 distal joints coupled
    data = mujoco.MjData(model)
    for a in range(model.nu):
        lo, hi = model.actuator_ctrlrange[a]
        data.ctrl[a] = lo + 0.6 * (hi - lo)
    for _ in range(1500):
        mujoco.mj_step(model, data)
    for joint, c in hand.coupled.items():
        q = lambda j: data.qpos[model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j)]]  # noqa: E731
        assert q(joint) == pytest.approx(c["ratio"] * q(c["driver"]), abs=0.02), joint
    driven = [model.jnt_qposadr[model.actuator_trnid[a, 0]] for a in range(model.nu)]
    np.testing.assert_allclose(data.qpos[driven], data.ctrl, atol=0.1)  # position servos settle against gravity


def test_synthetic_hand_fk_and_points(tri):
    _fk_matches_mujoco(tri)
    _points_on_their_geoms(tri)


def test_synthetic_hand_unknown_type_is_an_error_before_physics(tri, thesis_objects, grasp_physics):
    from tensorsyn.data.synthesizer import SynthesisConfig, synthesize

    with pytest.raises(ValueError, match=r"dataset.grasp_types for hand 'tri'.*unknown \['tripod'\]"):
        synthesize(tri, thesis_objects, grasp_physics, SynthesisConfig(grasp_types=["tripod"]), seed=0, progress=False)


@pytest.mark.slow
def test_synthetic_hand_datagen_store_and_synergy_fit(tri, thesis_objects, grasp_physics, tmp_path):
    """A few grasps synthesized and physics-verified with the synthetic hand, stored with its own
    two-type vocabulary, and synergy models fitted on them."""
    from tensorsyn.data.synthesizer import SynthesisConfig, dataset_manifest, synthesize
    from tensorsyn.synergy import CVAE, PCA

    cfg = SynthesisConfig(grasps_per_cell=3, habits=8, objects=["ball_small", "ball_medium"])
    td, report = synthesize(tri, thesis_objects, grasp_physics, cfg, seed=0, progress=False)
    assert report.n_verified >= 2, report
    assert td[schema.GRASP_TYPE].shape[1] == 2 and td[schema.POSTURE].shape[1] == 9
    manifest = dataset_manifest(tri, thesis_objects, grasp_physics, cfg, 0, report)
    loaded, m = load_dataset(save_dataset(td, tmp_path / "ds", manifest), tri)
    assert m["grasp_types"] == ["two_jaw", "three_jaw"] and set(m["counts"]["grasp_type"]) == {"two_jaw", "three_jaw"}
    held = loaded[loaded[schema.VERIFIED]]
    pca = PCA(tri, latent_dim=2).fit(held, seed=0, progress=False)
    z = pca.encode(held[schema.POSTURE], pca.condition_of(held))[2]
    assert z.shape == (len(held), 2)
    cvae = CVAE(tri, latent_dim=2, condition_keys=[schema.GRASP_TYPE], hidden=[16], epochs=5, batch_size=8, lr=1e-3,
                kl_weight=0.05).fit(held, seed=0, progress=False)
    decoded = cvae.decode(torch.zeros(2, 2), schema.one_hot(["two_jaw", "three_jaw"], tri.grasp_type_names))
    assert decoded.shape == (2, 9) and torch.isfinite(decoded).all()


@pytest.mark.slow
@pytest.mark.parametrize("name, grasp_type, obj", [("adroit", "tip_pinch", "ball_small"), ("icub", "adduction_grip", "ball_small")])
def test_shipped_hand_datagen_and_synergy_smoke(name, grasp_type, obj, thesis_objects, grasp_physics):
    """The datagen + synergy smoke in miniature: a few grasps synthesized and verified, a PCA fitted."""
    from tensorsyn.data.synthesizer import SynthesisConfig, synthesize
    from tensorsyn.synergy import PCA

    hand = instantiate(OmegaConf.load(CONF / "hand" / f"{name}.yaml"))
    cfg = SynthesisConfig(grasps_per_cell=2, habits=8, grasp_types=[grasp_type], objects=[obj])
    td, report = synthesize(hand, thesis_objects, grasp_physics, cfg, seed=0, progress=False)
    assert report.n_verified >= 1, report
    assert td[schema.GRASP_TYPE].shape[1] == len(hand.grasp_type_names)
    assert set(schema.decode(td[schema.GRASP_TYPE], hand.grasp_type_names)) == {grasp_type}
    held = td[td[schema.VERIFIED]]
    model = PCA(hand, latent_dim=1).fit(held if len(held) > 1 else td, seed=0, progress=False)
    assert torch.isfinite(model.decode(torch.zeros(1, 1))).all()


@pytest.mark.parametrize("name, expected", [
    # Shadow / ADROIT: all but the 2 wrist joints (fixed) and the 4 distal J0 (coupled to J1): 18 of 24
    ("shadow", [2, 3, 4, 6, 7, 8, 10, 11, 12, 14, 15, 16, 17, 19, 20, 21, 22, 23]),
    ("adroit", [2, 3, 4, 6, 7, 8, 10, 11, 12, 14, 15, 16, 17, 19, 20, 21, 22, 23]),
    # iCub: nothing fixed, the 4 distal joints coupled: its 7 motors
    ("icub", [0, 1, 2, 4, 5, 7, 9]),
])
def test_independent_joints_leave_out_the_fixed_and_the_coupled(name, expected):
    hand = instantiate(OmegaConf.load(CONF / "hand" / f"{name}.yaml"))
    assert hand.independent_joints == expected
    dependent = {hand.joints[i] for i in set(range(hand.n_joints)) - set(expected)}
    assert dependent == set(hand.fixed_joints) | set(hand.coupled)  # read from the config, not from names


def test_independent_joints_of_a_hand_without_fixed_or_coupled_joints(tri):
    assert tri.independent_joints == list(range(tri.n_joints))
    cfg = synthetic_hand_config(Path(tri.mjcf))
    held = HandSpec(**{**cfg, "fixed_joints": ["alpha_j0"], "coupled": {"beta_j2": {"driver": "beta_j1", "ratio": 1.0}}})
    assert held.independent_joints == [i for i, j in enumerate(cfg["joints"]) if j not in ("alpha_j0", "beta_j2")]
