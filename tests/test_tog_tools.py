"""Each training tool is winnable in this world (thesis 6.2: hammer, flashlight, light bulb): for each
tool and intent a scripted grasp with the 6-DoF palm and the joint head lifts it at that intent's
target, by the task's own success metric (MuJoCo, gravity, contacts), before any policy is asked to."""

from dataclasses import dataclass

import numpy as np
import pytest
from dm_control import composer
from omegaconf import OmegaConf

from tasks.arm import FloatingRobot
from tasks.tog import TogTask
from tensorsyn.data.demonstrations import generate_demonstrations
from tensorsyn.physics import PhysicsOptions
from tensorsyn.rl.action_space import JointActionHead
from tensorsyn.rl.targets import grasp_targets
from tensorsyn.tools import CATEGORIES, INTENTS
from tests.conftest import CONF

pytestmark = pytest.mark.usefixtures("one_thread")
PHYSICS = PhysicsOptions(timestep=0.005)
STEPS, APPROACH_STEPS, CLOSING_STEPS, HOLD_STEPS = 40, 12, 5, 8
LIFT = 0.15  # m above the target: where the palm goes once the hand has closed


@dataclass(frozen=True)
class Grasp:
    """A scripted grasp: the palm (its body origin, at the wrist) goes to ``approach`` m above the
    intent's target plus ``offset`` [x, y] (world frame; the fingers point along -y) while it turns
    towards ``turn`` (a rotation vector, at most ``rot_scale`` per axis per step), then down to
    ``offset``; at step ``close_at`` the four fingers close to (J2, J1) = ``fingers`` and the thumb
    to (THJ4, THJ3, THJ1, THJ0) = ``thumb`` over five steps; eight steps later the palm rises."""

    offset: tuple[float, float, float]
    approach: float
    fingers: tuple[float, float]
    thumb: tuple[float, float, float, float]
    close_at: int
    turn: tuple[float, float, float] = (0.0, 0.0, 0.0)


# Found by random search over these parameters on the zero-noise episode (a few hundred tries per tool
# and intent), then kept the one that also lifted best at the intended part with the training noise.
GRASPS = {
    ("hammer", "use"): Grasp((-0.025, 0.116, 0.052), 0.052, (1.322, 1.446), (0.812, 0.724, -0.302, -0.028), 25),
    ("hammer", "handoff"): Grasp((0.038, 0.103, 0.024), 0.05, (1.246, 1.32), (1.019, 0.344, -0.285, -0.541), 19,
                                 turn=(0.305, 0.464, -0.349)),
    ("flashlight", "use"): Grasp((-0.024, 0.128, 0.019), 0.079, (1.558, 1.317), (1.196, 0.701, 0.483, -0.244), 16,
                                 turn=(0.278, 0.388, 0.131)),
    ("flashlight", "handoff"): Grasp((-0.005, 0.079, 0.03), 0.06, (0.862, 1.35), (0.342, 0.592, 0.481, -0.058), 19,
                                     turn=(0.225, 0.041, -0.223)),
    ("bulb", "use"): Grasp((-0.026, 0.102, 0.042), 0.094, (1.439, 1.52), (1.064, 1.062, 0.483, -0.376), 18),
    ("bulb", "handoff"): Grasp((-0.026, 0.103, 0.048), 0.094, (1.18, 1.358), (0.739, 0.644, -0.141, -0.196), 23),
}


def demonstration_targets():
    """The grasp targets conf/tog.yaml trains with (its demonstrations, seed 0)."""
    demo = OmegaConf.load(CONF / "tog.yaml").grasps.demonstrations
    grasps, names = generate_demonstrations(CATEGORIES, demo.n_participants, demo.grasps_per_session, demo.consistency, seed=0)
    return grasp_targets(grasps, names, seed=0)


@pytest.fixture(scope="module")
def targets():
    return demonstration_targets()


def scripted_grasp(hand, targets, tool: str, intent: str, grasp: Grasp, at: str | None = None, episodes: int = 1,
                   noise: bool = False) -> list[tuple[float, dict]]:
    """Run ``grasp`` on ``tool`` under ``intent`` at the target of intent ``at`` (default: ``intent``'s)
    in the shipped task (6-DoF palm, joint head, floating base), ``episodes`` times (one env, seed 0),
    without the task's start noise or (``noise``) with the noise it trains with. Returns each
    episode's (return, last step's metrics)."""
    head = JointActionHead(hand)
    lo, hi = head.limits[head.free, 0].numpy(), head.limits[head.free, 1].numpy()
    free = [hand.joints[i] for i in head.free.tolist()]
    still = {} if noise else {"position_noise": 0.0, "yaw_noise": 0.0, "start_noise": 0.0}
    task = TogTask(hand, PHYSICS, head, targets, robot=FloatingRobot, tools=[tool], intent=intent, **still)
    env = composer.Environment(task, time_limit=STEPS * task.control_timestep - 1e-9, random_state=0,
                               strip_singleton_obs_buffer_dim=True)
    return [_episode(env, task, free, lo, hi, tool, INTENTS.index(at or intent), grasp) for _ in range(episodes)]


def _episode(env, task, free, lo, hi, tool, part, grasp: Grasp) -> tuple[float, dict]:
    env.reset()
    d, body = env.physics.data, task._prop_bodies[0]
    rot_scale = task._rot_scale
    turn, turned = np.asarray(grasp.turn), np.zeros(3)
    total = 0.0
    for t in range(STEPS):
        if t < grasp.close_at:  # follow the target until the fingers close (the tool settles, or is nudged)
            target = d.xpos[body] + d.xmat[body].reshape(3, 3) @ task._targets[tool][part]
        closed = float(np.clip((t - grasp.close_at + 1) / CLOSING_STEPS, 0.0, 1.0))
        height = grasp.approach if t < APPROACH_STEPS else LIFT if t >= grasp.close_at + HOLD_STEPS else grasp.offset[2]
        rotate = np.clip(turn - turned, -rot_scale, rot_scale)
        turned += rotate
        posture = {f"{f}J{j}": closed * q for f in ("FF", "MF", "RF", "LF") for j, q in zip((2, 1), grasp.fingers)}
        if closed:
            posture.update(zip(("THJ4", "THJ3", "THJ1", "THJ0"), grasp.thumb))
        q = np.zeros(len(free))
        for joint, value in posture.items():
            q[free.index(f"robot0:{joint}")] = value
        palm = target + [grasp.offset[0], grasp.offset[1], height]
        move = np.clip((palm - task.robot.palm_pose(env.physics)[0]) / task._ee_scale, -1, 1)
        step = env.step(np.concatenate([move, rotate / rot_scale, 2 * (q - lo) / (hi - lo) - 1]))
        total += float(step.reward)
        if step.last():  # the tool fell off the table (the episode ends early)
            break
    return total, dict(task._metrics)


@pytest.mark.slow
@pytest.mark.parametrize("tool,intent", list(GRASPS))
def test_scripted_grasp_lifts_the_tool_at_the_intended_part(shadow, targets, tool, intent):
    """Lifted above ``lift_height`` while the thumb and a finger hold it (the task's success), the
    grasp point nearer this intent's target than the other's (``oriented``)."""
    [(_, m)] = scripted_grasp(shadow, targets, tool, intent, GRASPS[tool, intent])
    assert m["success"] == 1.0 and m["oriented"] == 1.0, m["target_distances"]


@pytest.mark.slow
@pytest.mark.parametrize("tool,intent", list(GRASPS))
def test_scripted_grasp_survives_the_training_noise(shadow, targets, tool, intent):
    """Not a knife-edge staging: with the tool's position and yaw and the palm's start drawn as in
    training, the same open-loop script still lifts the tool at the intended part in half of six
    episodes or more."""
    episodes = scripted_grasp(shadow, targets, tool, intent, GRASPS[tool, intent], episodes=6, noise=True)
    wins = [m["success"] == 1.0 and m["oriented"] == 1.0 for _, m in episodes]
    assert sum(wins) >= 3, [m["target_distances"].round(3).tolist() for _, m in episodes]
