"""The task-oriented grasping world: tools, robots, operational space control, the TorchRL env."""

import mujoco
import numpy as np
import pytest
import torch
from dm_control import composer, mjcf
from torchrl.envs.utils import check_env_specs

from tensorsyn.sim.arena import GraspArena
from tasks.arm import FloatingRobot, JacoRobot
from tests.conftest import floating_robot
from functools import partial

from tasks.tog import TogTask, make_tog_env
from tasks.tools import ToolProp
from tensorsyn.data.demonstrations import generate_demonstrations
from tensorsyn.physics import PhysicsOptions
from tensorsyn.rl.action_space import JointActionHead, SynergyActionHead
from tensorsyn.rl.targets import grasp_targets
from tensorsyn.synergy import PCA
from tensorsyn.tools import CATEGORIES, tool, variants

pytestmark = pytest.mark.usefixtures("one_thread")
PHYSICS = PhysicsOptions(timestep=0.005)
FLOATING = partial(FloatingRobot)


def tog_env(hand, head, targets, episode_steps, **task):
    """The env as conf/tog.yaml `task` builds it, with the floating robot and ``task`` overrides."""
    return make_tog_env(partial(TogTask, robot=FLOATING, **task), hand=hand, physics=PHYSICS, hand_action=head,
                        targets=targets, episode_steps=episode_steps, seed=0)


@pytest.fixture(scope="module")
def targets():
    grasps, names = generate_demonstrations(CATEGORIES, n_participants=4, grasps_per_session=2)
    return grasp_targets(grasps, names)


@pytest.mark.parametrize("name", ["hammer", "flashlight", "bulb", "hammer_2", "bulb_3"])
def test_tools_rest_on_the_table(name):
    """Dropped just above a plane, each tool settles with its lowest point on it and stays put."""
    spec = tool(name)
    arena = composer.Arena()
    arena.mjcf_model.worldbody.add("geom", type="plane", size=[1, 1, 0.1])
    frame = arena.add_free_entity(ToolProp(spec))
    frame.pos = [0, 0, spec.rest_height + 0.002]
    physics = mjcf.Physics.from_mjcf_model(arena.mjcf_model)
    for _ in range(500):
        physics.step()
    body = physics.bind(frame)
    assert physics.data.qvel[:3] == pytest.approx(np.zeros(3), abs=0.02)
    assert abs(body.xpos[:2]).max() < 0.02
    assert body.xpos[2] < spec.rest_height + 0.005
    assert np.isclose(physics.model.body_subtreemass[body.element_id], spec.mass)


def test_three_unseen_variants_per_category():
    for category in CATEGORIES:
        vs = variants(category)
        assert len({v.name for v in vs}) == 3 and all(v.category == category for v in vs)
        assert all(v.parts != tool(category).parts for v in vs)
    with pytest.raises(KeyError, match="hammer_4"):
        tool("hammer_4")


def test_osc_moves_the_end_effector_toward_the_commanded_displacement(shadow):
    arena = GraspArena(floor_z=0.0)
    robot = JacoRobot(arena, shadow, base_pos=(0.0, 0.25, 0.0))
    PHYSICS.apply_to_mjcf(arena.mjcf_model)
    physics = mjcf.Physics.from_mjcf_model(arena.mjcf_model)
    robot.bind(physics)
    palm_quat = np.array([0.5, 0.5, -0.5, 0.5])
    robot.reset(physics, np.array([0.55, 0.0, 0.42]), palm_quat)
    start, _ = robot.palm_pose(physics)
    command = np.array([0.04, 0.0, -0.02])
    for step in range(25):            # 1 s at 25 Hz: the command once, then hold the target
        robot.displace(physics, command if step == 0 else np.zeros(3), None)
        for _ in range(8):
            physics.step()
    moved = robot.palm_pose(physics)[0] - start
    assert np.linalg.norm(moved - command) < 0.25 * np.linalg.norm(command), moved
    assert robot.osc.jacobian(physics.data.ptr).shape == (6, 6)


def test_floating_base_follows_displacements(shadow):
    robot, physics = floating_robot(shadow, PHYSICS, [0.5, 0.5, -0.5, 0.5])
    start = robot.palm_pose(physics)[0]
    for _ in range(10):
        robot.displace(physics, np.array([0.0, 0.01, 0.0]), None)
        for _ in range(8):
            physics.step()
    moved = robot.palm_pose(physics)[0] - start
    assert moved[1] == pytest.approx(0.1, abs=0.02) and abs(moved[[0, 2]]).max() < 0.01


def test_env_specs_and_episode(shadow, targets):
    env = tog_env(shadow, JointActionHead(shadow), targets, 6, tools=["hammer", "bulb"])
    check_env_specs(env)
    r = env.rollout(6, break_when_any_done=False)
    assert r["next", "done"][-1].item() and not r["next", "done"][:-1].any()
    assert r["action"].shape[-1] == 6 + 18  # 6-DoF palm, the 18 joints neither coupled nor held (the wrist)
    assert r["observation"].shape[-1] == 7 + 24 + 3 + 3 + 4 + 2 + 3
    assert torch.isfinite(r["next", "reward"]).all()
    assert (r["next", "success"] == 0).all()  # six random steps do not lift a tool


def test_diverging_physics_ends_the_episode(shadow, targets):
    """A step that blows up the simulation (as PPO's exploration once did on the Jaco) ends the episode
    with reward 0 instead of raising out of the training loop."""
    env = tog_env(shadow, JointActionHead(shadow), targets, 6)
    td = env.reset()
    env.base_env._env.physics.data.qvel[:] = np.nan
    td = env.rand_step(td)
    assert td["next", "done"].item() and td["next", "reward"].item() == 0.0 and td["next", "diverged"].item() == 1.0
    td = env.reset()
    assert torch.isfinite(td["observation"]).all()


def test_only_thumb_and_finger_contacts_make_a_grasp(shadow, targets):
    """The lift reward needs the thumb and a finger on the tool: a forearm alone (PPO's first exploit) is no grasp."""
    env = tog_env(shadow, JointActionHead(shadow), targets, 2)
    env.reset()
    task, physics = env.base_env._env.task, env.base_env._env.physics
    model = physics.model.ptr
    digit = {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, model.geom_bodyid[g]).split("/")[-1]: task._digit[g]
             for g in range(model.ngeom) if model.geom_bodyid[g] > 0}
    assert digit["robot0:forearm"] == -1 and digit["robot0:palm"] == -1
    assert digit["robot0:thdistal"] == 0 and digit["robot0:ffmiddle"] == 1 and digit["robot0:lfproximal"] == 4
    assert not task.grasped(physics.data.ptr, task.episode[0])  # the open hand starts above the tool


def test_rewarded_tips_and_thumb_follow_the_roles_not_the_fingertip_order(shadow, targets):
    """The hand YAML's ``roles`` name the thumb, index and middle tips: with ``fingertips`` and
    ``digits`` listed little finger first, the task rewards and checks the same digits as the
    shipped Shadow hand (where the roles are the first three fingertips)."""
    from dataclasses import replace

    def bound(hand):
        env = tog_env(hand, JointActionHead(hand), targets, 2)
        env.reset()
        task, physics = env.base_env._env.task, env.base_env._env.physics
        model = physics.model.ptr
        sites = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, i).split("/")[-1] for i in task._tip_ids]
        return sites, list(hand.digits)[task._thumb]

    reordered = replace(shadow, fingertips=dict(reversed(list(shadow.fingertips.items()))),
                        digits=dict(reversed(list(shadow.digits.items()))))
    assert list(reordered.fingertips)[:3] == ["lf", "rf", "mf"]
    assert bound(reordered) == bound(shadow) == (["robot0:S_thtip", "robot0:S_fftip", "robot0:S_mftip"], "th")


def test_category_ablation_and_synergy_action(shadow, targets):
    grasps, _ = generate_demonstrations(("hammer",), n_participants=4, grasps_per_session=2)
    from hydra.utils import instantiate
    from omegaconf import OmegaConf
    from tests.conftest import CONF
    from tensordict import TensorDict

    retarget = instantiate(OmegaConf.load(CONF / "retarget/shadow.yaml"), _partial_=True)(hand=shadow)
    postures = TensorDict({"posture": retarget(grasps["keypoints"])}, batch_size=[grasps.batch_size[0]])
    head = SynergyActionHead(shadow, partial(PCA, latent_dim=2))
    with pytest.raises(RuntimeError, match="call fit"):
        head.to_posture(torch.zeros(2))
    head.fit(postures, seed=0)
    env = tog_env(shadow, head, targets, 3, observe_category=False, rotation=False)
    r = env.rollout(3)
    assert r["action"].shape[-1] == 3 + 2                          # the translation-only variant
    assert r["observation"].shape[-1] == 7 + 24 + 3 + 3 + 4 + 2   # no category one-hot
    q = head.to_posture(torch.tensor([[-1.0, -1.0], [1.0, 1.0]]))
    assert (q >= head.limits[:, 0] - 1e-6).all() and (q <= head.limits[:, 1] + 1e-6).all()


def test_unknown_tool_or_intent_is_an_error(shadow, targets):
    with pytest.raises(ValueError, match="no grasp targets"):
        TogTask(shadow, PHYSICS, JointActionHead(shadow), {}, robot=FLOATING)
    with pytest.raises(ValueError, match="intent='throw'"):
        TogTask(shadow, PHYSICS, JointActionHead(shadow), targets, robot=FLOATING, intent="throw")


@pytest.mark.slow
def test_scripted_handle_grasp_lifts_the_hammer_and_pays_for_the_use_intent(shadow):
    """The use intent is learnable here: a grasp of the 1.4 cm handle at the use target (from the
    demonstrations conf/tog.yaml trains with; tests/test_tog_tools.py) lifts the hammer, and the same
    grasp earns clearly more under the use intent (its target) than under handoff (the head's)."""
    from tests.test_tog_tools import GRASPS, demonstration_targets, scripted_grasp

    demo_targets = demonstration_targets()
    [(use, m)] = scripted_grasp(shadow, demo_targets, "hammer", "use", GRASPS["hammer", "use"])
    assert m["success"] == 1.0 and m["oriented"] == 1.0
    [(handoff, m)] = scripted_grasp(shadow, demo_targets, "hammer", "handoff", GRASPS["hammer", "use"], at="use")
    assert m["success"] == 1.0 and m["oriented"] == 0.0  # the same lift, nearer the other intent's target
    assert use > 1.5 * handoff, (use, handoff)


@pytest.mark.slow
def test_jaco_starts_over_the_table_and_holds_the_palm(shadow, targets):
    """robot=jaco: the start pose's links clear the table (the first IK seed's solution is 29 cm inside
    it, which threw the arm across the scene), the palm holds its pose while the hand moves, and random
    actions neither diverge nor leave the workspace over the table."""
    from hydra.utils import instantiate
    from omegaconf import OmegaConf
    from tests.conftest import CONF

    robot = instantiate(OmegaConf.load(CONF / "robot/jaco.yaml"))
    env = make_tog_env(partial(TogTask, robot=robot), hand=shadow, physics=PHYSICS, hand_action=JointActionHead(shadow),
                       targets=targets, episode_steps=40, seed=0)
    td = env.reset()
    task, physics = env.base_env.composer_env.task, env.base_env.composer_env.physics
    assert task.robot._clears_world(physics.model.ptr, physics.data.ptr)
    start = td["palm_position"].clone()
    hold = torch.zeros(env.action_spec.shape)
    hold[6:] = -1  # the hand's joints to their limits, no arm command
    for _ in range(20):
        td["action"] = hold
        out, td = env.step_and_maybe_reset(td)
    assert (out["next", "palm_position"] - start).norm() < 0.01
    lo, hi = (torch.as_tensor(b, dtype=torch.float32) for b in task._workspace)
    torch.manual_seed(0)
    diverged = 0
    for _ in range(120):
        td["action"] = torch.rand(env.action_spec.shape) * 2 - 1
        out, td = env.step_and_maybe_reset(td)
        diverged += int(out["next", "diverged"].item())
        palm = out["next", "palm_position"]
        assert (palm > lo - 0.05).all() and (palm < hi + 0.05).all(), palm
    assert diverged == 0
