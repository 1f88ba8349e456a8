"""The batched TOG env (env=batched) is the composer env's task, stepped many worlds at a time."""

from functools import partial

import pytest
import torch
from tensordict import TensorDict

from tasks.arm import FloatingRobot, JacoRobot
from tasks.tog import TogTask, make_tog_envs
from tasks.tog_batched import make_batched_tog_env
from tensorsyn.data.demonstrations import generate_demonstrations
from tensorsyn.physics import PhysicsOptions
from tensorsyn.rl.action_space import JointActionHead, SynergyActionHead
from tensorsyn.rl.targets import grasp_targets
from tensorsyn.synergy import PCA
from tensorsyn.tools import CATEGORIES

pytestmark = pytest.mark.usefixtures("one_thread")


@pytest.fixture(scope="module")
def parts(shadow):
    grasps, names = generate_demonstrations(CATEGORIES, n_participants=4, grasps_per_session=2)
    from hydra.utils import instantiate
    from omegaconf import OmegaConf

    from tests.conftest import CONF

    retarget = instantiate(OmegaConf.load(CONF / "retarget/shadow.yaml"), _partial_=True)(hand=shadow)
    postures = TensorDict({"posture": retarget(grasps["keypoints"])}, batch_size=[grasps.batch_size[0]])
    return grasp_targets(grasps, names), SynergyActionHead(shadow, partial(PCA, latent_dim=3)).fit(postures, seed=0)


def _rollout(env, actions, reset_at: int):
    """Steps under ``actions`` [T, n, dim] (episodes end and restart on their own); at step
    ``reset_at`` world 1 alone is reset mid-episode."""
    td, out = env.reset(), []
    for t, a in enumerate(actions):
        if t == reset_at:
            mask = torch.zeros(env.batch_size[0], 1, dtype=torch.bool)
            mask[1] = True
            td = env.reset(td.set("_reset", mask))
        td["action"] = a
        td, following = env.step_and_maybe_reset(td)
        out.append(td["next"].exclude("_reset").clone())
        td = following
    return torch.stack(out, 1)


@pytest.mark.parametrize("space,rotation", [("joint", False), ("pca", True)])
def test_batched_env_equals_the_composer_env(shadow, parts, space, rotation):
    """Same seeds, same action sequence: every observation, reward and done flag of the batched env
    equals the composer envs' (three tools, episodes ending and restarting, one world reset alone)."""
    targets, pca = parts
    head = pca if space == "pca" else JointActionHead(shadow)
    task = partial(TogTask, robot=partial(FloatingRobot), tools=["hammer", "flashlight", "bulb"], rotation=rotation)
    kw = dict(hand=shadow, physics=PhysicsOptions(timestep=0.005), hand_action=head, targets=targets, episode_steps=6,
              n_envs=3, seed=1)
    composer, batched = make_tog_envs(task, **kw), make_batched_tog_env(task, **kw)
    assert batched.batch_size == composer.batch_size == torch.Size([3])
    actions = torch.rand(15, 3, composer.action_spec.shape[-1], generator=torch.Generator().manual_seed(0)) * 2 - 1
    expected, got = _rollout(composer, actions, reset_at=4), _rollout(batched, actions, reset_at=4)
    assert set(got.keys(True, True)) == set(expected.keys(True, True))
    assert expected["done"].sum() == 5  # two episodes ended in worlds 0 and 2, one in world 1 (reset at step 4)
    assert len(set(expected["intent"].argmax(-1).flatten().tolist())) == 2
    for key in expected.keys(True, True):
        assert got[key].dtype == expected[key].dtype, key
        torch.testing.assert_close(got[key], expected[key], rtol=1e-6, atol=1e-6, msg=key)
    composer.close()
    batched.close()


def test_batched_env_takes_the_floating_robot_only(shadow, parts):
    targets, _ = parts
    with pytest.raises(ValueError, match="env=composer"):
        make_batched_tog_env(partial(TogTask, robot=partial(JacoRobot)), hand=shadow, physics=PhysicsOptions(timestep=0.005),
                             hand_action=JointActionHead(shadow), targets=targets, episode_steps=4, n_envs=2, seed=0)


def test_threaded_worlds_equal_one_thread(shadow, parts):
    """``nthread`` > 1 steps chunks of the worlds on a thread pool (5 worlds on 3 threads: uneven chunks);
    each world's physics is its own ``MjData``, so every observation, reward and done flag equals the
    one-thread env's bitwise, through episode ends, restarts and a lone reset."""
    import threading

    targets, pca = parts
    task = partial(TogTask, robot=partial(FloatingRobot), tools=["hammer", "flashlight", "bulb"])
    kw = dict(hand=shadow, physics=PhysicsOptions(timestep=0.005), hand_action=pca, targets=targets, episode_steps=6,
              n_envs=5, seed=2)
    one, threaded = make_batched_tog_env(task, nthread=1, **kw), make_batched_tog_env(task, nthread=3, **kw)
    stepped_on, advance = set(), threaded.base_env._advance

    def recording(worlds):
        stepped_on.add(threading.get_ident())
        advance(worlds)

    threaded.base_env._advance = recording
    actions = torch.rand(14, 5, one.action_spec.shape[-1], generator=torch.Generator().manual_seed(1)) * 2 - 1
    expected, got = _rollout(one, actions, reset_at=3), _rollout(threaded, actions, reset_at=3)
    assert len(stepped_on) == 3 and threading.get_ident() not in stepped_on
    assert expected["done"].sum() >= 5
    for key in expected.keys(True, True):
        assert torch.equal(got[key], expected[key]), key
    one.close()
    threaded.close()
