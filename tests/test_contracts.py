"""Module contracts, TorchRL style: every library TensorDict module runs on ``td.select(*in_keys)``,
writes exactly its ``out_keys``, reads and writes through ``set_keys`` remaps, and its boundary checks
name the key, what was expected and the value seen.

``CASES`` lists ``(name, factory)``; ``factory()`` returns ``(module, example_td)`` where
``example_td`` holds at least ``module.in_keys`` and the module's outputs are deterministic.
"""

from __future__ import annotations

import functools
from pathlib import Path

import pytest
import torch
from hydra.utils import instantiate
from omegaconf import OmegaConf
from tensordict import TensorDict

from tensorsyn.contracts import MissingKeyError
from tensorsyn.data import schema
from tensorsyn.control import GraspSizeController, SynergyForcePolicy
from tensorsyn.control.keys import FINGERTIP_FORCE, FINGERTIP_ROTATION, GRASP_SIZE, GRASP_TYPE
from tensorsyn.rl.action_space import JointActionHead, SynergyActionHead
from tensorsyn.rl.policy import ActorCritic
from tensorsyn.sampling import GraspSampler
from tensorsyn.sampling.keys import OBJECT_TYPE
from tensorsyn.synergy import CVAE, PCA, RegraspTrajectory
from tensorsyn.synergy.keys import SYNERGY_Z
from tensorsyn.synergy.synthetic import synthetic_grasps

HAND = instantiate(OmegaConf.load(Path(__file__).resolve().parents[1] / "conf/hand/shadow.yaml"))
TIPS = list(HAND.fingertips)
GRASP_TIPS = [TIPS.index(t) for t in ("th", "ff", "mf")]
B = 3

pytestmark = pytest.mark.usefixtures("one_thread")


@functools.lru_cache(maxsize=None)
def _data():
    return synthetic_grasps(HAND, 120)


@functools.lru_cache(maxsize=None)
def _pca():
    return PCA(HAND, 3).fit(_data(), seed=0)


@functools.lru_cache(maxsize=None)
def _cvae():
    """Conditioned on grasp type and grasp size, as the force policy needs."""
    return CVAE(HAND, 2, condition_keys=["grasp_type", "grasp_size"], epochs=3).fit(_data(), seed=0, progress=False)


def _rows(n: int = B, start: int = 0):
    return _data()[start:start + n].clone()


def _encoder(model):
    def factory():
        module = model().encoder
        td = _rows()
        return module, (model().conditioner(td) if model().conditioned else td)
    return factory


def _decoder(model):
    def factory():
        module = model().decoder
        td = model().encoder(model().conditioner(_rows()) if model().conditioned else _rows())
        return module, td.exclude("posture")
    return factory


def _conditioner():
    return _cvae().conditioner, _rows()


def _trajectory(model, offset=None):
    def factory():
        module = RegraspTrajectory(model() if model else None, steps=4, condition_offset=offset)
        return module, TensorDict(start=_rows(), goal=_rows(start=B), batch_size=[B])
    return factory


def _reading(td, force: float = 0.02):
    td.set(FINGERTIP_FORCE, torch.tensor([0.01, 0.0, force], dtype=torch.float64).expand(B, len(TIPS), 3).clone())
    td.set(FINGERTIP_ROTATION, torch.eye(3, dtype=torch.float64).expand(B, len(TIPS), 3, 3).clone())
    return td


def _controller(**kw):
    return GraspSizeController(n_tips=len(TIPS), tips=GRASP_TIPS, g_min=0.0, g_max=0.1, **kw)


def _controller_case(**kw):
    def factory():
        module = _controller(**kw)
        return module, _reading(module.reset((B,)))
    return factory


def _policy(feedback: bool):
    def factory():
        module = SynergyForcePolicy(_cvae(), _controller() if feedback else None, "tripod", HAND.grasp_type_names,
                                    aperture=False)
        td = module.reset(torch.zeros(B, _cvae().latent_dim), torch.full((B,), 0.06))
        return module, _reading(td)
    return factory


# The chapter-5 cascade (posture -> position -> rotation) and one whose rotation conditions the position.
CASCADE = {"posture": {"targets": ["posture"], "condition": ["grasp_type", "grasp_size", "object_type"]},
           "position": {"targets": ["position"], "condition": ["posture", "grasp_type", "object_grasp_size"]},
           "rotation": {"targets": ["rotation"], "condition": ["position", "posture", "object_type"]}}
ROTATION_FIRST = {"posture": CASCADE["posture"],
                  "rotation": {"targets": ["rotation"], "condition": ["posture", "object_type"]},
                  "position": {"targets": ["position"], "condition": ["rotation", "posture", "object_grasp_size"]}}


@functools.lru_cache(maxsize=None)
def _sampler(stages: str):
    """A sampler trained for one epoch on the synthetic grasps, two objects, positions and rotations added."""
    td = _data()[:64].clone()
    obj = torch.arange(64) % 2
    td.set(OBJECT_TYPE, torch.nn.functional.one_hot(obj, 2).float())
    td.set(schema.SIDE_SIZE, td[GRASP_SIZE] + 0.005)
    td.set(schema.OBJECT_GRASP_SIZE, td[GRASP_SIZE] + 0.015)
    td.set(schema.POSITION, torch.tensor([0.0, -0.05, 0.1]) + 0.01 * torch.randn(64, 3, generator=torch.Generator().manual_seed(0)))
    td.set(schema.ROTATION, torch.tensor([[1.0, 0.0, 0.0, 0.0], [0.0, 0.6, 0.0, 0.8]])[obj])
    types = sorted({HAND.grasp_type_names[i] for i in td[GRASP_TYPE].argmax(-1).tolist()})
    sampler = GraspSampler(HAND, {"cascade": CASCADE, "rotation_first": ROTATION_FIRST}[stages], latent_dim=2, hidden=[8],
                           epochs=1, batch_size=64)
    return sampler.fit(td, ["a", "b"], types, seed=0, progress=False)


def _grasps(stages: str = "cascade"):
    """Condition rows and the grasps sampled for them: inputs for any stage."""
    sampler = _sampler(stages)
    td = sampler.condition(sampler.info["grasp_types"][0], "a", float(_data()[GRASP_SIZE][0]) + 0.005, n=B)
    return sampler.sample(td, torch.Generator().manual_seed(0))


def _sampler_case(stages: str = "cascade", stage: str | None = None):
    def factory():
        sampler = _sampler(stages)
        return (sampler if stage is None else sampler.stage(stage)), _grasps(stages)
    return factory


def _head_case(synergy: bool):
    def factory():
        head = SynergyActionHead(HAND, functools.partial(PCA, latent_dim=2)).fit(_data(), seed=0) if synergy \
            else JointActionHead(HAND)
        return head, TensorDict(hand_action=torch.linspace(-1.2, 1.2, B * head.dim).reshape(B, head.dim), batch_size=[B])
    return factory


def _actor_critic(recurrent=None):
    torch.manual_seed(0)
    return ActorCritic(6, 3, recurrent=recurrent, mlp=[8], critic_mlp=[8], init_scale=0.6)


def _actor_critic_case():
    return _actor_critic(), TensorDict(observation=torch.linspace(-1, 1, B * 6).reshape(B, 6), batch_size=[B])


CASES = [
    ("pca.encoder", _encoder(_pca)),
    ("pca.decoder", _decoder(_pca)),
    ("cvae.encoder", _encoder(_cvae)),
    ("cvae.decoder", _decoder(_cvae)),
    ("conditioner", _conditioner),
    ("trajectory.joint", _trajectory(None)),
    ("trajectory.pca", _trajectory(_pca)),
    ("trajectory.cvae_offset", _trajectory(_cvae, {"grasp_size": -0.005})),
    ("controller.tangential", _controller_case()),
    ("controller.net", _controller_case(release_test="net")),
    ("controller.no_release", _controller_case(release=False)),
    ("policy.feedback", _policy(True)),
    ("policy.open_loop", _policy(False)),
    # --- sampler stages, action heads (K2) ---
    ("sampler", _sampler_case()),
    ("sampler.posture", _sampler_case(stage="posture")),
    ("sampler.position", _sampler_case(stage="position")),
    ("sampler.rotation", _sampler_case(stage="rotation")),
    ("sampler.position_given_rotation", _sampler_case("rotation_first", "position")),
    ("action.joint", _head_case(False)),
    ("action.pca", _head_case(True)),
    ("actor_critic", _actor_critic_case),
]
PARAMS = [pytest.param(factory, id=name) for name, factory in CASES]


def _leaves(td) -> set:
    return set(td.keys(include_nested=True, leaves_only=True))


def _nested(key) -> tuple:
    return (key,) if isinstance(key, str) else tuple(key)


def _call(module, td):
    """``module(td)`` with the global RNG seeded, so a sampling module draws the same twice."""
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(0)
        return module(td)


@pytest.mark.parametrize("factory", PARAMS)
def test_runs_on_its_in_keys_and_writes_exactly_its_out_keys(factory):
    module, td = factory()
    inputs = td.select(*module.in_keys)
    out = _call(module, inputs.clone())
    assert set(module.out_keys) <= _leaves(out), f"declared but not written: {set(module.out_keys) - _leaves(out)}"
    assert _leaves(out) == _leaves(inputs) | set(module.out_keys), \
        f"written but not declared: {_leaves(out) - _leaves(inputs) - set(module.out_keys)}"


@pytest.mark.parametrize("factory", PARAMS)
def test_set_keys_moves_every_key_and_keeps_the_outputs(factory):
    module, td = factory()
    expected = _call(module, td.select(*module.in_keys).clone())
    old_in, old_out = list(module.in_keys), list(module.out_keys)
    assert module.set_keys(**{name: ("renamed", *_nested(getattr(module.tensor_keys, name)))
                              for name in module.accepted_keys()}) is module
    assert len(module.in_keys) == len(old_in) and len(module.out_keys) == len(old_out)
    assert all(_nested(key)[0] == "renamed" for key in [*module.in_keys, *module.out_keys])
    moved = td.empty()
    for old, new in zip(old_in, module.in_keys):
        moved.set(new, td.get(old).clone())
    out = _call(module, moved)
    assert _leaves(out) == set(module.in_keys) | set(module.out_keys)
    for old, new in zip(old_out, module.out_keys):
        torch.testing.assert_close(out.get(new), expected.get(old), equal_nan=True, msg=f"{new} != {old}")
    module.set_keys(**{name: None for name in module.accepted_keys()})  # None: back to the defaults
    assert list(module.in_keys) == old_in and list(module.out_keys) == old_out


def test_set_keys_refuses_a_name_it_does_not_accept():
    with pytest.raises(ValueError, match=r"\['latent'\] not accepted; accepted keys are \[.*'synergy_z'"):
        _pca().decoder.set_keys(latent="z")


# ---- boundary errors name the key, what was expected and the value seen -----------------------------
def test_latent_of_the_wrong_width_names_the_key_and_width():
    z = TensorDict({SYNERGY_Z: torch.zeros(B, 5)}, [B])
    with pytest.raises(ValueError, match=r"pca.decoder: \('synergy', 'z'\) \(latent point\) has shape \[3, 5\]; "
                                         r"expected width 3"):
        _pca().decoder(z)


def test_posture_of_the_wrong_width_names_the_key():
    with pytest.raises(ValueError, match=rf"pca.encoder: 'posture' .* has shape \[3, 20\]; expected width {HAND.n_joints}"):
        _pca().encoder(TensorDict(posture=torch.zeros(B, 20), batch_size=[B]))


def test_missing_rotation_is_a_key_error_naming_it():
    ctrl = _controller()
    td = _reading(ctrl.reset((B,))).exclude(FINGERTIP_ROTATION)
    with pytest.raises(MissingKeyError, match=r"GraspSizeController needs \['fingertip_rotation'\]"):
        ctrl(td)
    with pytest.raises(KeyError):
        ctrl(td)


def test_grasp_size_in_cm_names_the_key_the_range_and_the_unit():
    td = _rows()
    td.set(GRASP_SIZE, torch.tensor([2.0, 5.0, 8.0]))
    with pytest.raises(ValueError, match=r"conditioner: 'grasp_size' values must lie in \[.*\] m; got 2 to 8 "
                                         r"\(the model was trained on"):
        _cvae().conditioner(td)
    policy = SynergyForcePolicy(_cvae(), None, "tripod", HAND.grasp_type_names, aperture=False)
    with pytest.raises(ValueError, match=r"SynergyForcePolicy: 'grasp_size' values must lie in .* m; got 5 to 5"):
        policy.reset(torch.zeros(B, 2), torch.full((B,), 5.0))


def test_a_grasp_size_within_the_margin_is_accepted():
    """A little extrapolation past the trained sizes is no unit error."""
    lo, hi = _cvae().condition_ranges[GRASP_SIZE]
    td = _rows()
    td.set(GRASP_SIZE, torch.tensor([lo - 0.5 * (hi - lo), hi, hi + 0.5 * (hi - lo)]))
    assert torch.isfinite(_cvae().conditioner(td)["condition"]).all()


def test_all_zero_one_hot_names_the_key_and_row():
    td = _rows()
    one_hot = td[GRASP_TYPE].clone()
    one_hot[1] = 0.0
    td.set(GRASP_TYPE, one_hot)
    with pytest.raises(ValueError, match=r"conditioner: 'grasp_type' must be a one-hot .* row 1 is \[0\.0, 0\.0"):
        _cvae().conditioner(td)


def test_forces_in_millinewtons_name_the_key_and_the_unit():
    ctrl = _controller()
    td = _reading(ctrl.reset((B,)), force=500.0)  # 0.5 N written in mN
    with pytest.raises(ValueError, match=r"'fingertip_force' magnitudes at the grasp's fingertips must lie in "
                                         r"\[0, 100\] N; got 500 to 500 \(forces are in newtons, not mN"):
        ctrl(td)


def test_zero_rotation_matrices_name_the_key():
    ctrl = _controller()
    td = _reading(ctrl.reset((B,)))
    td.set(FINGERTIP_ROTATION, torch.zeros(B, len(TIPS), 3, 3, dtype=torch.float64))
    with pytest.raises(ValueError, match=r"'fingertip_rotation' must hold rotation matrices .* matrix 0"):
        ctrl(td)


# ---- sampler, action heads, actor-critic (K2) ------------------------------------------------------
def _bad(key, change, stages: str = "cascade"):
    td = _grasps(stages)
    td.set(key, change(td.get(key).clone()))
    return td


def test_sampler_all_zero_one_hot_names_the_key_and_row():
    with pytest.raises(ValueError, match=r"sampler stage 'posture': 'grasp_type' must be a one-hot of width "
                                         rf"{len(HAND.grasp_types)} over \['tripod'.* row 0 is \[0\.0, 0\.0"):
        _sampler("cascade")(_bad(GRASP_TYPE, torch.zeros_like))


def test_sampler_object_one_hot_of_the_wrong_width_names_the_key():
    with pytest.raises(ValueError, match=r"'object_type' \(one-hot over the training objects\) has shape \[3, 3\]; "
                                         r"expected width 2"):
        _sampler("cascade")(_bad(OBJECT_TYPE, lambda v: torch.cat([v, torch.zeros(B, 1)], -1)))


def test_sampler_grasp_size_in_cm_names_the_key_the_range_and_the_unit():
    with pytest.raises(ValueError, match=r"'grasp_size' values must lie in \[0, 0.3\] m; got .* "
                                         r"\(sizes are in metres; 2-8 would be centimetres\)"):
        _sampler("cascade")(_bad(GRASP_SIZE, lambda v: v * 100))


def test_sampler_position_in_mm_names_the_key_and_the_unit():
    with pytest.raises(ValueError, match=r"sampler stage 'rotation': 'position' values must lie in \[-1, 1\] m"):
        _sampler("cascade").stage("rotation")(_bad(schema.POSITION, lambda v: v * 1000))


def test_sampler_posture_in_degrees_names_the_key_and_the_unit():
    with pytest.raises(ValueError, match=r"sampler stage 'position': 'posture' values must lie in .* rad"):
        _sampler("cascade").stage("position")(_bad(schema.POSTURE, torch.rad2deg))


def test_sampler_zero_quaternion_names_the_key():
    with pytest.raises(ValueError, match=r"sampler stage 'position': 'rotation' quaternion norms must lie in "
                                         r"\[0.999, 1.001\] ; got 0 to 0"):
        _sampler("rotation_first").stage("position")(_bad(schema.ROTATION, torch.zeros_like, "rotation_first"))


def test_sampler_missing_condition_names_the_key_and_how_to_build_it():
    td = _grasps().exclude(schema.OBJECT_GRASP_SIZE)
    with pytest.raises(MissingKeyError, match=r"GraspSampler needs \['object_grasp_size'\].*GraspSampler.condition"):
        _sampler("cascade")(td)


def test_synergy_action_of_the_wrong_latent_width_names_the_key_and_width():
    head, td = _head_case(True)()
    with pytest.raises(ValueError, match=r"pca action head: 'hand_action' has shape \[3, 5\]; expected a last dimension "
                                         r"of 2 \(the pca synergy's latent width\)"):
        head(TensorDict(hand_action=torch.zeros(B, 5), batch_size=[B]))
    with pytest.raises(ValueError, match=r"\('hand', 'a'\) has shape \[3, 5\]"):
        head.set_keys(action=("hand", "a")).to_posture(torch.zeros(B, 5))


def test_observation_of_the_wrong_width_names_the_key():
    with pytest.raises(ValueError, match=r"ActorCritic: 'observation' \(the task's observables, concatenated\) has "
                                         r"shape \[3, 7\]; expected width 6"):
        _actor_critic()(TensorDict(observation=torch.zeros(B, 7), batch_size=[B]))


def test_recurrent_actor_critic_runs_on_its_in_keys_and_remaps_the_observation():
    """With a GRU, the in_keys add TorchRL's recurrent state and ``is_init`` (set by its primer); our keys move."""
    from torchrl.modules import GRUModule

    policy = _actor_critic(functools.partial(GRUModule, hidden_size=4))
    td = TensorDict(observation=torch.zeros(B, 6), is_init=torch.ones(B, 1, dtype=torch.bool),
                    recurrent_state=torch.zeros(B, 1, 4), batch_size=[B])
    assert set(policy.in_keys) == {"observation", "recurrent_state", "is_init"}
    out = policy(td.select(*policy.in_keys))
    assert set(policy.out_keys) <= _leaves(out) and ("next", "recurrent_state") in policy.out_keys
    policy.set_keys(observation=("obs", "x"), embedding=("obs", "h"))
    assert policy.actor.in_keys[0] == ("obs", "x") and ("obs", "h") in policy.out_keys
    moved = td.exclude("observation").set(("obs", "x"), td["observation"])
    torch.testing.assert_close(policy(moved)["action"], out["action"])
