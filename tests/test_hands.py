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


def _digit(name: str, pos: str, axes: tuple[str, str, str], ranges: tuple[str, str, str], mesh: bool = False) -> str:
    """A digit of capsules and a tip site; ``mesh``: capsule-shaped meshes ``link<k>`` and no site."""
    xml, close = "", ""
    for k, length in enumerate(_LINKS):
        shape = f'type="mesh" mesh="link{k}"' if mesh else f'type="capsule" fromto="0 0 0 0 0 {length}" size="{_R}"'
        xml += (f'<body name="{name}{k}" pos="{pos if k == 0 else f"0 0 {_LINKS[k - 1]}"}">'
                f'<joint name="{name}_j{k}" axis="{axes[k]}" range="{ranges[k]}"/>'
                f'<geom name="{name}{k}_c" {shape} contype="1" conaffinity="0"/>')
        close += "</body>"
    site = "" if mesh else f'<site name="{name}_tipsite" pos="0 0 {_LINKS[-1] + _R}" size="0.002"/>'
    return xml + site + close


_FLEX = ("1 0 0",) * 3
_BEND = ("0 1.4",) * 3
_GAMMA_AXES, _GAMMA_RANGES = ("0 1 0", "-1 0 0", "-1 0 0"), ("-0.6 0.6", "0 1.4", "0 1.4")
_BASE_SIZE, _BASE_POS = (0.035, 0.015, 0.04), (0.0, -0.02, -0.04)
SYNTH_MJCF = f"""<mujoco model="tri">
  <compiler angle="radian"/>
  <option timestep="0.002"/>
  <default><joint damping="0.1" armature="0.001"/><position kp="1" forcerange="-1 1"/></default>
  <worldbody>
    <body name="mount">
      <body name="base" pos="0 0 0">
        <inertial pos="0 0 0" mass="0.2" diaginertia="1e-4 1e-4 1e-4"/>
        <geom name="base_c" type="box" size="{' '.join(map(str, _BASE_SIZE))}" pos="{' '.join(map(str, _BASE_POS))}" contype="1" conaffinity="0"/>
        {_digit("alpha", "-0.018 0 0", _FLEX, _BEND)}
        {_digit("beta", "0.018 0 0", _FLEX, _BEND)}
        {_digit("gamma", "0 -0.075 0", _GAMMA_AXES, _GAMMA_RANGES)}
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
        "palm_body": "base", "palm_normal": [0, -1, 0], "world_quat": [0.5, 0.5, 0.5, 0.5],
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


# ---- its low-DoF variant, as a hand from another package would come -------------------------------
# The same geometry, but: each digit's distal joint coupled to the middle one (equality), 6 actuators,
# collision geoms that are meshes only (capsule-shaped ones on the links, a box-shaped one on the
# base), no fingertip sites, and the hand modelled with fingers along +x and the palm facing +z of its
# root body ("frame" turns the tri's geometry so), which `mount` undoes.
def _capsule_mesh(length: float, r: float = _R, n: int = 12) -> str:
    """Vertices of a capsule surface from z=0 to z=length (a ring every quarter, two rings per cap)."""
    rings = [(z, r) for z in np.linspace(0, length, 5)]
    rings += [(z, r * np.cos(phi)) for phi in (np.pi / 6, np.pi / 3) for z in (-r * np.sin(phi), length + r * np.sin(phi))]
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    v = [(rr * np.cos(a), rr * np.sin(a), z) for z, rr in rings for a in t] + [(0, 0, -r), (0, 0, length + r)]
    return " ".join(f"{x:.6g}" for p in v for x in p)


def _box_mesh(size=_BASE_SIZE, pos=_BASE_POS) -> str:
    corners = np.stack(np.meshgrid(*[[-1, 1]] * 3), -1).reshape(-1, 3) * size + pos
    return " ".join(f"{x:.6g}" for x in corners.ravel())


_COUPLED = {f"{d}_j2": {"driver": f"{d}_j1", "ratio": 1.0} for d in ("gamma", "alpha", "beta")}
LODO_ASSETS = (f'<mesh name="palm" vertex="{_box_mesh()}"/>'
               + "".join(f'<mesh name="link{k}" vertex="{_capsule_mesh(length)}"/>' for k, length in enumerate(_LINKS)))
LODO_MJCF = f"""<mujoco model="lodo">
  <compiler angle="radian"/>
  <option timestep="0.002"/>
  <default><joint damping="0.1" armature="0.001"/><position kp="1" forcerange="-1 1"/></default>
  <asset>{LODO_ASSETS}</asset>
  <worldbody>
    <body name="mount">
      <body name="frame" xyaxes="0 -1 0 0 0 -1">
        <body name="base">
          <inertial pos="0 0 0" mass="0.2" diaginertia="1e-4 1e-4 1e-4"/>
          <geom name="base_c" type="mesh" mesh="palm" contype="1" conaffinity="0"/>
          {_digit("alpha", "-0.018 0 0", _FLEX, _BEND, mesh=True)}
          {_digit("beta", "0.018 0 0", _FLEX, _BEND, mesh=True)}
          {_digit("gamma", "0 -0.075 0", _GAMMA_AXES, _GAMMA_RANGES, mesh=True)}
        </body>
      </body>
    </body>
  </worldbody>
  <equality>{"".join(f'<joint joint1="{j}" joint2="{c["driver"]}" polycoef="0 {c["ratio"]} 0 0 0"/>' for j, c in _COUPLED.items())}</equality>
  <actuator>{"".join(f'<position name="act_{d}{k}" joint="{d}_j{k}" ctrlrange="{"-0.6 0.6" if (d, k) == ("gamma", 0) else "0 1.4"}"/>'
                     for d in ("alpha", "beta", "gamma") for k in range(2))}</actuator>
</mujoco>"""


def lodo_hand_config(mjcf: Path) -> dict:
    cfg = synthetic_hand_config(mjcf)
    return {**cfg, "name": "lodo", "coupled": _COUPLED, "collision_boxes": ["base"],
            "fingertips": {tip: f"{tip}_derived_tip" for tip in cfg["fingertips"]},
            "mount": {"fingers": [1, 0, 0], "palm": [0, 0, 1]}}


@pytest.fixture(scope="module")
def lodo(tmp_path_factory):
    path = tmp_path_factory.mktemp("lodo") / "lodo.xml"
    path.write_text(LODO_MJCF)
    return HandSpec(**lodo_hand_config(path))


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
    couplings_follow_in_physics(hand, model, tolerance=0.02)


def couplings_follow_in_physics(hand, model, tolerance: float) -> None:
    """With every actuator at 60% of its range for 3 s, each coupled joint sits at ratio x its driver
    (within ``tolerance`` rad) and the position servos reach their targets against gravity."""
    data = mujoco.MjData(model)
    for a in range(model.nu):
        lo, hi = model.actuator_ctrlrange[a]
        data.ctrl[a] = lo + 0.6 * (hi - lo)
    for _ in range(1500):
        mujoco.mj_step(model, data)
    for joint, c in hand.coupled.items():
        q = lambda j: data.qpos[model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j)]]  # noqa: E731
        assert q(joint) == pytest.approx(c["ratio"] * q(c["driver"]), abs=tolerance), joint
    driven = [model.jnt_qposadr[model.actuator_trnid[a, 0]] for a in range(model.nu)]
    np.testing.assert_allclose(data.qpos[driven], data.ctrl, atol=0.1)


def test_synthetic_hand_fk_and_points(tri):
    _fk_matches_mujoco(tri)
    _points_on_their_geoms(tri)


def _set_posture(model, data, hand, q) -> None:
    for j, value in zip(hand.joints, q.tolist()):
        data.qpos[model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j)]] = value
    mujoco.mj_kinematics(model, data)


def test_low_dof_hand_fk_points_mount_and_actuators(lodo, tri):
    _fk_matches_mujoco(lodo)
    _points_on_their_geoms(lodo)
    model, ref = hand_model(lodo), hand_model(tri)
    assert model.nu == 6 and model.neq == 3 and lodo.independent_joints == [0, 1, 3, 4, 6, 7]
    data, ref_data = mujoco.MjData(model), mujoco.MjData(ref)
    # `mount` undoes the modelled frame: every body is where the tri hand has it, at any posture
    for q in lodo.apply_coupling(random_postures(lodo, 4)):
        _set_posture(model, data, lodo, q)
        _set_posture(ref, ref_data, tri, q)
        for b in range(1, ref.nbody):
            i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, ref.body(b).name)
            np.testing.assert_allclose(data.xpos[i], ref_data.xpos[b], atol=1e-9)
            np.testing.assert_allclose(data.xmat[i], ref_data.xmat[b], atol=1e-9)
    # ... so the fingers point along +z and the palm faces -y, with the root body as the hand frame
    _set_posture(model, data, lodo, torch.zeros(lodo.n_joints))
    finger = data.xpos[model.body("alpha2").id] - data.xpos[model.body("alpha0").id]
    np.testing.assert_allclose(finger / np.linalg.norm(finger), [0, 0, 1], atol=1e-9)
    np.testing.assert_allclose(data.xmat[model.body("base").id].reshape(3, 3) @ lodo.palm_normal, [0, -1, 0], atol=1e-9)
    np.testing.assert_allclose(data.xmat[model.body("mount").id], np.eye(3).ravel())
    assert lodo.frame_body == lodo.root_body


def test_mesh_collision_geoms_become_fitted_primitives_that_cover_them(lodo, tri):
    """Each mesh collision geom is now a capsule (a box for `collision_boxes`) of the same name, as
    the tri hand's; the mesh stays, visual only; the fit covers the mesh's vertices."""
    from tensorsyn.hands import fitting

    model, ref = hand_model(lodo), hand_model(tri)
    data, ref_data = mujoco.MjData(model), mujoco.MjData(ref)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_kinematics(ref, ref_data)
    names = lambda m: sorted(m.geom(g).name for g in range(m.ngeom) if m.geom_contype[g] or m.geom_conaffinity[g])  # noqa: E731
    assert names(model) == names(ref)
    for name in names(ref):
        g, r, visual = model.geom(name).id, ref.geom(name).id, model.geom(f"{name}_visual").id
        assert model.geom_type[g] == ref.geom_type[r] and model.geom_type[visual] == mujoco.mjtGeom.mjGEOM_MESH
        assert model.geom_contype[visual] == model.geom_conaffinity[visual] == 0
        assert model.geom_bodyid[g] == model.geom_bodyid[visual] and model.geom_contype[g] == 1
        np.testing.assert_allclose(model.geom_size[g], ref.geom_size[r], atol=1e-4)
        np.testing.assert_allclose(data.geom_xpos[g], ref_data.geom_xpos[r], atol=1e-4)
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, model.geom_quat[g])
        fit = {"type": "box" if name == "base_c" else "capsule", "size": model.geom_size[g][:3 if name == "base_c" else 2],
               "pos": model.geom_pos[g], "rot": rot.reshape(3, 3)}
        covered, volume = fitting.coverage(fitting.geom_vertices(model, visual), fit, 1e-4)
        assert covered == 1.0 and volume <= 1.0 + 1e-9, (name, covered, volume)  # a box fits exactly


def test_mesh_fits_are_cached(tmp_path, monkeypatch):
    from tensorsyn.hands import fitting

    monkeypatch.setenv("TENSORSYN_CACHE", str(tmp_path / "cache"))
    (tmp_path / "lodo.xml").write_text(LODO_MJCF)
    first = hand_model(HandSpec(**lodo_hand_config(tmp_path / "lodo.xml")))
    assert len(list((tmp_path / "cache" / "hands").glob("lodo-fits-*.json"))) == 1

    def refit(*args, **kwargs):
        raise AssertionError("fitted again despite the cache")

    monkeypatch.setattr(fitting, "fit_primitive", refit)
    second = hand_model(HandSpec(**lodo_hand_config(tmp_path / "lodo.xml")))
    np.testing.assert_array_equal(first.geom_size, second.geom_size)
    np.testing.assert_array_equal(first.geom_quat, second.geom_quat)


def test_a_mesh_its_primitive_does_not_cover_is_an_error(tmp_path, monkeypatch):
    monkeypatch.setenv("TENSORSYN_CACHE", str(tmp_path / "cache"))
    (tmp_path / "lodo.xml").write_text(LODO_MJCF)
    cfg = lodo_hand_config(tmp_path / "lodo.xml")
    with pytest.raises(ValueError, match=r"capsule fitted to mesh collision geom 'base_c' .*does not cover.*collision_boxes"):
        hand_model(HandSpec(**{**cfg, "collision_boxes": []}))  # a box-shaped palm mesh as a capsule
    with pytest.raises(ValueError, match=r"collision_boxes names \['nowhere'\]"):
        hand_model(HandSpec(**{**cfg, "collision_boxes": ["nowhere"]}))


def test_missing_fingertip_sites_are_derived_at_the_pads(tmp_path, caplog):
    import logging

    (tmp_path / "lodo.xml").write_text(LODO_MJCF)
    hand = HandSpec(**lodo_hand_config(tmp_path / "lodo.xml"))
    with caplog.at_level(logging.INFO, logger="tensorsyn.hands.mjcf"):
        model = hand_model(hand)
    for tip, site in hand.fingertips.items():
        pad = hand.contact_points[hand.pads[tip]]
        s = model.site(site).id
        assert model.site_bodyid[s] == model.body(pad.body).id
        np.testing.assert_allclose(model.site_pos[s], pad.pos)
        assert f"fingertip site {site!r} derived at pad point {hand.pads[tip]!r}" in caplog.text


def _box_stl(size=_BASE_SIZE, pos=_BASE_POS) -> bytes:
    """A binary STL of a box: two triangles per face."""
    import struct

    triangles = []
    for axis in range(3):
        u, v = [a for a in range(3) if a != axis]
        for sign in (-1, 1):
            def corner(su, sv):
                c = np.zeros(3)
                c[axis], c[u], c[v] = sign, su, sv
                return c * size + pos
            triangles += [(corner(-1, -1), corner(1, -1), corner(1, 1)), (corner(-1, -1), corner(1, 1), corner(-1, 1))]
    out = b"\0" * 80 + struct.pack("<I", len(triangles))
    for t in triangles:
        out += struct.pack("<12fH", 0, 0, 0, *np.ravel(t), 0)
    return out


def test_removed_attribute_is_dropped_with_a_warning_and_paths_still_resolve(tmp_path, monkeypatch):
    """`<option apirate>` (gone from MuJoCo) is dropped with a warning; the cleaned copy, written to
    the cache, still finds the included file and the meshes of a relative meshdir."""
    monkeypatch.setenv("TENSORSYN_CACHE", str(tmp_path / "cache"))
    (tmp_path / "model").mkdir()
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "palm.stl").write_bytes(_box_stl())
    assets = LODO_ASSETS.replace(f'<mesh name="palm" vertex="{_box_mesh()}"/>', '<mesh name="palm" file="palm.stl"/>')
    (tmp_path / "model" / "assets.xml").write_text(f"<mujoco><asset>{assets}</asset></mujoco>")
    text = (LODO_MJCF.replace(f"<asset>{LODO_ASSETS}</asset>", '<include file="assets.xml"/>')
            .replace('<compiler angle="radian"/>', '<compiler angle="radian" meshdir="../meshes"/>')
            .replace('<option timestep="0.002"/>', '<option apirate="50" timestep="0.002"/>'))
    (tmp_path / "model" / "hand.xml").write_text(text)
    with pytest.raises(ValueError, match="apirate"):
        mujoco.MjSpec.from_file(str(tmp_path / "model" / "hand.xml"))
    hand = HandSpec(**lodo_hand_config(tmp_path / "model" / "hand.xml"))
    with pytest.warns(UserWarning, match=r"hand.xml: dropped the attribute apirate= of <option>"):
        model = hand_model(hand)
    assert model.opt.timestep == 0.002 and model.geom_type[model.geom("base_c").id] == mujoco.mjtGeom.mjGEOM_BOX
    np.testing.assert_allclose(model.geom_size[model.geom("base_c").id], _BASE_SIZE, atol=1e-6)
    assert len(list((tmp_path / "cache" / "hands").glob("hand-clean-*.xml"))) == 1


def test_mount_forms_agree_and_bad_ones_are_errors():
    cfg = synthetic_hand_config(Path("unused.xml"))
    axes = HandSpec(**{**cfg, "mount": {"fingers": [1, 0, 0], "palm": [0, 0, 2], "pos": [0, 0, 0.1]}}).mount
    quat = HandSpec(**{**cfg, "mount": {"pos": [0, 0, 0.1], "quat": axes["quat"]}}).mount
    assert axes["pos"] == (0, 0, 0.1) and np.allclose(axes["quat"], quat["quat"])
    assert HandSpec(**cfg).mount is None
    with pytest.raises(ValueError, match="not parallel"):
        HandSpec(**{**cfg, "mount": {"fingers": [1, 0, 0], "palm": [2, 0, 0]}})
    with pytest.raises(ValueError, match=r"`mount` must be"):
        HandSpec(**{**cfg, "mount": {"fingers": [1, 0, 0]}})


def test_grasp_ik_samples_spheres_and_names_a_hand_without_collision_primitives(tmp_path):
    from tensorsyn.data.grasp_ik import GraspIK

    box = f'type="box" size="{" ".join(map(str, _BASE_SIZE))}"'
    (tmp_path / "sphere.xml").write_text(SYNTH_MJCF.replace(box, 'type="sphere" size="0.02"'))
    ik = GraspIK(HandSpec(**synthetic_hand_config(tmp_path / "sphere.xml")))
    radii = [r for g, r in zip(ik.sample_geom, ik.sample_radius.tolist()) if g == "base_c"]
    assert radii == [0.02]
    (tmp_path / "none.xml").write_text(SYNTH_MJCF.replace('contype="1"', 'contype="0"'))
    with pytest.raises(ValueError, match=r"hand 'tri': no collision capsule, box or sphere"):
        GraspIK(HandSpec(**synthetic_hand_config(tmp_path / "none.xml")))


def test_synthetic_hand_unknown_type_is_an_error_before_physics(tri, thesis_objects, grasp_physics):
    from tensorsyn.data.synthesizer import SynthesisConfig, synthesize

    with pytest.raises(ValueError, match=r"dataset.grasp_types for hand 'tri'.*unknown \['tripod'\]"):
        synthesize(tri, thesis_objects, grasp_physics, SynthesisConfig(grasp_types=["tripod"]), seed=0, progress=False)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["tri", "lodo"])
def test_synthetic_hand_datagen_store_and_synergy_fit(name, request, thesis_objects, grasp_physics, tmp_path):
    """A few grasps synthesized and physics-verified with the synthetic hand (and its low-DoF, mesh-only
    variant), stored with its own two-type vocabulary, and synergy models fitted on them."""
    from tensorsyn.data.synthesizer import SynthesisConfig, dataset_manifest, synthesize
    from tensorsyn.synergy import CVAE, PCA

    tri = request.getfixturevalue(name)
    cfg = SynthesisConfig(grasps_per_cell=3, habits=8, objects=["ball_small", "ball_medium"])
    td, report = synthesize(tri, thesis_objects, grasp_physics, cfg, seed=0, progress=False)
    assert report.n_verified >= 3, report  # latent_dim + 2 for the fits below
    assert td[schema.GRASP_TYPE].shape[1] == 2 and td[schema.POSTURE].shape[1] == 9
    manifest = dataset_manifest(tri, thesis_objects, grasp_physics, cfg, 0, report)
    loaded, m = load_dataset(save_dataset(td, tmp_path / "ds", manifest), tri)
    assert m["grasp_types"] == ["two_jaw", "three_jaw"] and set(m["counts"]["grasp_type"]) == {"two_jaw", "three_jaw"}
    held = loaded[loaded[schema.VERIFIED]]
    pca = PCA(tri, latent_dim=1).fit(held, seed=0, progress=False)
    z = pca.encode(held[schema.POSTURE], pca.condition_of(held))[2]
    assert z.shape == (len(held), 1)
    cvae = CVAE(tri, latent_dim=1, condition_keys=[schema.GRASP_TYPE], hidden=[16], epochs=5, batch_size=8, lr=1e-3,
                kl_weight=0.05).fit(held, seed=0, progress=False)
    decoded = cvae.decode(torch.zeros(2, 1), schema.one_hot(["two_jaw", "three_jaw"], tri.grasp_type_names))
    assert decoded.shape == (2, 9) and torch.isfinite(decoded).all()


@pytest.mark.slow
@pytest.mark.parametrize("name, grasp_type, obj", [("adroit", "tip_pinch", "ball_small"), ("icub", "adduction_grip", "ball_small")])
def test_shipped_hand_datagen_and_synergy_smoke(name, grasp_type, obj, thesis_objects, grasp_physics):
    """The datagen + synergy smoke in miniature: a few grasps synthesized and verified, a PCA fitted
    (on latent_dim + 2 = 3 grasps, the fewest a fit accepts)."""
    from tensorsyn.data.synthesizer import SynthesisConfig, synthesize
    from tensorsyn.synergy import PCA

    hand = instantiate(OmegaConf.load(CONF / "hand" / f"{name}.yaml"))
    cfg = SynthesisConfig(grasps_per_cell=3, habits=8, grasp_types=[grasp_type], objects=[obj])
    td, report = synthesize(hand, thesis_objects, grasp_physics, cfg, seed=0, progress=False)
    assert report.n_verified >= 1, report
    assert td[schema.GRASP_TYPE].shape[1] == len(hand.grasp_type_names)
    assert set(schema.decode(td[schema.GRASP_TYPE], hand.grasp_type_names)) == {grasp_type}
    held = td[td[schema.VERIFIED]]
    model = PCA(hand, latent_dim=1).fit(held, seed=0, progress=False)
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
