"""The thesis' action space (6.1.2): a 6-DoF palm displacement, the wrist owned by the arm for every head."""

from functools import partial

import mujoco
import numpy as np
import pytest
import torch
from dm_control import mjcf
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf
from tensordict import TensorDict

from tasks.arm import FloatingRobot, JacoRobot
from tasks.tog import TogTask, make_tog_env
from tensorsyn.data.demonstrations import generate_demonstrations
from tensorsyn.physics import PhysicsOptions
from tensorsyn.rl.action_space import JointActionHead, SynergyActionHead
from tensorsyn.rl.targets import grasp_targets
from tensorsyn.rotations import quat_difference, quat_to_matrix
from tensorsyn.sim.arena import GraspArena
from tensorsyn.synergy import PCA, VAE
from tensorsyn.tools import CATEGORIES
from tests.conftest import CONF, floating_robot

pytestmark = pytest.mark.usefixtures("one_thread")
PHYSICS = PhysicsOptions(timestep=0.005)
PALM_DOWN = np.array([0.5, 0.5, -0.5, 0.5])


@pytest.fixture(scope="module")
def heads(shadow):
    """The three hand action heads, the synergy ones fitted on retargeted demonstrations (a short VAE)."""
    from hydra.utils import instantiate

    grasps, _ = generate_demonstrations(CATEGORIES, n_participants=4, grasps_per_session=2)
    retarget = instantiate(OmegaConf.load(CONF / "retarget/shadow.yaml"), _partial_=True)(hand=shadow)
    postures = TensorDict({"posture": retarget(grasps["keypoints"])}, batch_size=[grasps.batch_size[0]])
    return {"joint": JointActionHead(shadow),
            "pca": SynergyActionHead(shadow, partial(PCA, latent_dim=2)).fit(postures, seed=0),
            "vae": SynergyActionHead(shadow, partial(VAE, latent_dim=2, epochs=3)).fit(postures, seed=0)}


@pytest.fixture(scope="module")
def targets():
    grasps, names = generate_demonstrations(CATEGORIES, n_participants=4, grasps_per_session=2)
    return grasp_targets(grasps, names)


def test_default_is_the_6dof_palm_on_all_three_tools():
    """The shipped config trains the thesis' set-up: 6-DoF palm, hammer, flashlight and bulb; the
    3-DoF translation is the named variant task.task.rotation=false."""
    with initialize_config_dir(str(CONF), version_base="1.3"):
        cfg = compose("tog")
    assert cfg.task.task.rotation is True and list(cfg.task.task.tools) == list(CATEGORIES)


def test_every_head_holds_the_wrist(shadow, heads):
    """No head commands the hand's fixed (wrist) joints: the arm's palm pose owns the wrist. The joint
    head has no action for them, and whatever action any head gets, its posture holds them at 0."""
    held = [shadow.joint_index(j) for j in shadow.fixed_joints]
    assert held, "the Shadow hand's wrist joints are its fixed_joints"
    assert not set(held) & set(heads["joint"].free.tolist())
    assert heads["joint"].dim == shadow.n_joints - len(shadow.coupled) - len(held)
    g = torch.Generator().manual_seed(0)
    for name, head in heads.items():
        action = torch.rand(256, head.dim, generator=g) * 2 - 1
        posture = head.to_posture(torch.cat([action, -torch.ones(1, head.dim), torch.ones(1, head.dim)]))
        assert (posture[:, held] == 0).all(), name
        free = [i for i in range(shadow.n_joints) if i not in held]
        assert posture[:, free].std(0).max() > 1e-3, name  # the head does move the rest of the hand


def test_every_head_sends_the_wrist_actuators_the_same_controls(shadow, heads, targets):
    """In the env, each head's controls of the wrist actuators are the same (0) for any action, as
    every head hands the palm's orientation to the arm."""
    for name, head in heads.items():
        env = make_tog_env(partial(TogTask, robot=partial(FloatingRobot)), hand=shadow, physics=PHYSICS,
                           hand_action=head, targets=targets, episode_steps=5, seed=0)
        env.reset()
        task, physics = env.base_env.composer_env.task, env.base_env.composer_env.physics
        model = physics.model.ptr
        wrist = [i for i in task.ctrl_ids
                 if mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, model.actuator_trnid[i, 0]).split("/")[-1]
                 in shadow.fixed_joints]
        assert len(wrist) == len(shadow.fixed_joints)
        assert env.action_spec.shape[-1] == 6 + head.dim
        torch.manual_seed(0)
        env.rollout(5, break_when_any_done=False)
        assert (physics.data.ctrl[wrist] == 0).all(), name


def _turned(quat, start) -> np.ndarray:
    """The world-frame rotation vector from orientation ``start`` to ``quat``."""
    return quat_to_matrix(start) @ quat_difference(quat, start)


def test_floating_palm_turns_about_itself(shadow):
    """A rotation command turns the palm by it (world frame) about the palm, not about the base 29 cm
    behind it: ten steps of 0.05 rad about z turn the palm 0.5 rad and move it < 1 cm."""
    robot, physics = floating_robot(shadow, PHYSICS, PALM_DOWN)
    pos0, quat0 = robot.palm_pose(physics)
    for _ in range(10):
        robot.displace(physics, np.zeros(3), np.array([0.0, 0.0, 0.05]))
        for _ in range(8):
            physics.step()
    for _ in range(16):  # settle on the last target
        physics.step()
    pos, quat = robot.palm_pose(physics)
    np.testing.assert_allclose(_turned(quat, quat0), [0.0, 0.0, 0.5], atol=0.03)
    assert np.linalg.norm(pos - pos0) < 0.01


def test_floating_target_turns_no_further_than_its_lead(shadow):
    """A target turned while the hand cannot follow (here: the base held at the start pose) stops
    ``max_lead_rot`` ahead of it, as its position stops ``max_lead`` ahead."""
    robot, physics = floating_robot(shadow, PHYSICS, PALM_DOWN)
    d = physics.data.ptr
    base = d.qpos[None, robot.state_qpos].copy()
    pos, quat = d.mocap_pos[None, robot.mocap_id].copy(), d.mocap_quat[None, robot.mocap_id].copy()
    for _ in range(30):
        pos, quat = robot.moved_target(base, pos, quat, np.array([[0.0, 0.0, -0.01]]), np.array([[0.05, 0.0, 0.0]]))
    lead = np.linalg.norm(quat_difference(quat[0], base[0, 3:]))
    assert robot.max_lead_rot - 0.05 - 1e-9 <= lead <= robot.max_lead_rot
    assert np.abs(pos - base[:, :3]).max() <= robot.max_lead + 1e-12


@pytest.mark.slow
def test_jaco_osc_turns_the_palm(shadow):
    """robot=jaco: the operational space controller follows orientation targets, a 0.3 rad turn of
    the palm about the vertical (in 6 steps of 0.05) with the palm's position held."""
    from hydra.utils import instantiate

    arena = GraspArena(floor_z=0.0)
    robot = instantiate(OmegaConf.load(CONF / "robot/jaco.yaml"))(arena, shadow)
    assert isinstance(robot, JacoRobot)
    PHYSICS.apply_to_mjcf(arena.mjcf_model)
    physics = mjcf.Physics.from_mjcf_model(arena.mjcf_model)
    robot.bind(physics)
    robot.reset(physics, np.array([0.55, 0.0, 0.42]), PALM_DOWN)
    pos0, quat0 = robot.palm_pose(physics)
    for step in range(25):  # 1 s at 25 Hz
        robot.displace(physics, np.zeros(3), np.array([0.0, 0.0, 0.05]) if step < 6 else None)
        for _ in range(8):
            physics.step()
    pos, quat = robot.palm_pose(physics)
    np.testing.assert_allclose(_turned(quat, quat0), [0.0, 0.0, 0.3], atol=0.05)
    assert np.linalg.norm(pos - pos0) < 0.02
