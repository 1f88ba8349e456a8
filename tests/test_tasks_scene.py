"""The grasp scene: index maps, frames, gravity, mounts and cheap object-size variants."""

import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "osmesa")

import hydra
import mujoco
import numpy as np
import pytest
import torch
from dm_control import mjcf
from mujoco import rollout
from omegaconf import OmegaConf

from tensorsyn.sim.arena import GraspArena
from tasks.hold import HoldTask
from tensorsyn.sim.props import Prop
from tensorsyn.sim.scene import build_grasp_scene
from tensorsyn.rotations import quat_to_matrix
from tensorsyn.hands import HandKinematics
from tensorsyn.hands.mjcf import joint_limits

CONF = Path(__file__).resolve().parents[1] / "conf"
POSE = ((0.1, -0.2, 0.3), (0.9, 0.1, -0.3, 0.2))  # not the default: exercises the transform


@pytest.fixture(scope="module")
def hand():
    return hydra.utils.instantiate(OmegaConf.load(CONF / "hand/shadow.yaml"))


@pytest.fixture(scope="module")
def objects():
    return hydra.utils.instantiate(OmegaConf.load(CONF / "objects/thesis.yaml"))


@pytest.fixture(scope="module")
def physics():
    return hydra.utils.instantiate(OmegaConf.load(CONF / "physics/grasp.yaml"))


@pytest.fixture(scope="module")
def scene(hand, objects, physics):
    return build_grasp_scene(hand, objects["box_small"], physics, hand_pose=POSE)


def _random_posture(hand, seed=0):
    lim = joint_limits(hand).double()
    g = torch.Generator().manual_seed(seed)
    return hand.apply_coupling(lim[:, 0] + (lim[:, 1] - lim[:, 0]) * torch.rand(hand.n_joints, generator=g, dtype=torch.float64))


@pytest.mark.parametrize("name", sorted(p.stem for p in (CONF / "hand").glob("*.yaml")))
def test_world_quat_turns_palm_down_and_fingers_along_x(name):
    """Every hand shares the mount convention (fingers +z, palm -y), so one world pose puts each palm down."""
    cfg = OmegaConf.load(CONF / "hand" / f"{name}.yaml")
    r = quat_to_matrix(np.asarray(cfg.world_quat, dtype=float))
    np.testing.assert_allclose(r @ np.asarray(cfg.palm_normal, dtype=float), [0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(r @ [0, 0, 1], [1, 0, 0], atol=1e-12)


def test_scene_mounts_the_hand_at_its_world_quat(physics):
    tilted = hydra.utils.instantiate(OmegaConf.load(CONF / "hand/shadow.yaml"), world_quat=[0.9, 0.1, -0.3, 0.2])
    np.testing.assert_allclose(build_grasp_scene(tilted, None, physics).hand_quat, tilted.world_quat, atol=1e-12)


def test_fingertips_match_kinematics_under_hand_pose(hand, scene):
    posture = _random_posture(hand)
    data = mujoco.MjData(scene.model)
    scene.set_state(data, posture.numpy())
    mujoco.mj_kinematics(scene.model, data)
    tips = HandKinematics(hand).fingertips(posture).numpy()
    expected = np.asarray(POSE[0]) + tips @ quat_to_matrix(POSE[1]).T
    np.testing.assert_allclose(data.site_xpos[scene.fingertip_site_ids], expected, atol=1e-6)


def test_index_maps_follow_names(hand, scene):
    m = scene.model
    for i, name in enumerate(hand.joints):
        assert m.joint(f"shadow/{name}").qposadr[0] == scene.hand_qpos_adr[i]
        assert m.joint(f"shadow/{name}").dofadr[0] == scene.hand_dof_adr[i]
    posture = _random_posture(hand, seed=1).numpy()
    ctrl = scene.posture_to_ctrl(np.stack([posture, posture]))
    assert ctrl.shape == (2, m.nu)
    for a in scene.actuator_ids:
        joint = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, m.actuator_trnid[a, 0]).removeprefix("shadow/")
        np.testing.assert_allclose(ctrl[:, a], np.clip(posture[hand.joint_index(joint)], *m.actuator_ctrlrange[a]))
    for point, geom in scene.point_geom_ids.items():
        assert m.geom(geom).name == f"shadow/{hand.contact_points[point].geom}"
    assert set(scene.point_geom_ids.values()) <= set(scene.hand_geom_ids)
    assert scene.object_geom_id not in scene.hand_geom_ids
    assert m.geom_bodyid[scene.object_geom_id] == scene.object_body_id
    assert m.body(scene.mount_body_id).name == f"shadow/{hand.root_body}"


def test_object_pose_round_trips_through_hand_frame(scene):
    data = mujoco.MjData(scene.model)
    pos, quat = np.array([0.03, -0.06, 0.35]), np.array([0.6, 0.0, 0.8, 0.0])
    scene.set_state(data, np.zeros(scene.n_joints), pos, quat)
    mujoco.mj_kinematics(scene.model, data)
    got_pos, got_quat = scene.object_pose_in_hand(data)
    np.testing.assert_allclose(got_pos, pos, atol=1e-12)
    np.testing.assert_allclose(got_quat, quat, atol=1e-12)


def test_prop_without_hand_falls_freely(objects, physics):
    arena = GraspArena()
    arena.add_free_entity(Prop(objects["ball_small"]))
    physics.apply_to_mjcf(arena.mjcf_model)
    model = mjcf.Physics.from_mjcf_model(arena.mjcf_model).model.ptr
    data = mujoco.MjData(model)
    while data.time < 0.2 - 1e-9:
        mujoco.mj_step(model, data)
    # Semi-implicit Euler: z_n = -g dt^2 n(n+1)/2.
    np.testing.assert_allclose(data.qpos[2], -0.5 * 9.81 * data.time * (data.time + physics.timestep), rtol=1e-6)


def test_grasped_box_is_held(hand, objects, physics):
    cfg = OmegaConf.load(CONF / "task/hold.yaml").task
    task = HoldTask(hand, objects["box_small"], physics, posture=cfg.posture,
                    object_pos=cfg.object_pos, object_quat=cfg.object_quat)
    scene = task.scene
    data = mujoco.MjData(scene.model)
    scene.set_state(data, task.posture, cfg.object_pos, cfg.object_quat)
    for _ in range(500):
        mujoco.mj_step(scene.model, data)
    pos, _ = scene.object_pose_in_hand(data)
    assert np.linalg.norm(pos - np.asarray(cfg.object_pos)) < 0.005
    assert scene.object_geom_id in data.contact.geom[: data.ncon]


def test_mocap_mount_moves_the_hand(hand, objects, physics):
    scene = build_grasp_scene(hand, None, physics, mount="mocap")
    assert scene.mocap_id >= 0 and scene.obj is None
    data = mujoco.MjData(scene.model)
    scene.set_state(data, np.zeros(hand.n_joints))
    mujoco.mj_forward(scene.model, data)
    tip0 = data.site_xpos[scene.fingertip_site_ids].copy()
    shift = np.array([0.05, -0.02, 0.1])
    data.mocap_pos[scene.mocap_id] += shift
    for _ in range(10):
        mujoco.mj_step(scene.model, data)
    np.testing.assert_allclose(data.xpos[scene.mount_body_id], scene.hand_pos + shift, atol=1e-9)
    np.testing.assert_allclose(data.site_xpos[scene.fingertip_site_ids], tip0 + shift, atol=1e-3)


def test_slides_mount_follows_world_axis_targets(hand, physics):
    scene = build_grasp_scene(hand, None, physics, mount="slides")
    assert len(scene.mount_qpos_adr) == 3 and len(scene.mount_actuator_ids) == 3
    data = mujoco.MjData(scene.model)
    scene.set_state(data, np.zeros(hand.n_joints))
    target = np.array([0.0, 0.01, -0.02])
    data.ctrl[scene.mount_actuator_ids] = target
    for _ in range(500):
        mujoco.mj_step(scene.model, data)
    np.testing.assert_allclose(data.xpos[scene.mount_body_id] - scene.hand_pos, target, atol=2e-3)


def test_object_variant_matches_a_fresh_build(hand, objects, physics, scene):
    variant = scene.object_variant(objects["box_large"])
    fresh = build_grasp_scene(hand, objects["box_large"], physics, hand_pose=POSE).model
    for size in ("nq", "nv", "nu", "nbody", "ngeom", "nbvh", "nsensordata", "nmocap"):
        assert getattr(variant, size) == getattr(scene.model, size)
    np.testing.assert_allclose(variant.geom_size[scene.object_geom_id], objects["box_large"].size)
    for name in ("geom_size", "geom_rbound", "geom_aabb", "bvh_aabb", "body_mass", "body_inertia",
                 "body_subtreemass", "body_invweight0", "dof_invweight0", "actuator_acc0"):
        np.testing.assert_allclose(getattr(variant, name), getattr(fresh, name), rtol=1e-9, atol=1e-12, err_msg=name)
    assert scene.model.geom_size[scene.object_geom_id, 0] == objects["box_small"].size[0]  # original untouched
    with pytest.raises(ValueError):
        scene.object_variant(objects["ball_small"])
    # Same size signature: one rollout call over both models.
    data = mujoco.MjData(scene.model)
    scene.set_state(data, np.zeros(scene.n_joints), (0.0, -0.1, 0.4))
    state = np.empty(mujoco.mj_stateSize(scene.model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_getState(scene.model, data, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    states, _ = rollout.rollout([scene.model, variant], data, state, nstep=5)
    assert states.shape[:2] == (2, 5)
