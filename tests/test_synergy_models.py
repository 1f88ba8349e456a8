"""Synergy models: the shared interface, each model's defining behaviour, configs and bad input."""

from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir
from hydra.utils import instantiate
from omegaconf import OmegaConf
from tensordict import TensorDict
from tensordict.nn import InteractionType, TensorDictSequential, set_interaction_type

from tensorsyn.synergy import AE, BCGPLVM, CVAE, PCA, VAE, Conditioner, load, reconstruction_error
from tensorsyn.synergy.nets import MIN_SCALE
from tensorsyn.synergy.gplvm import GaussianNLL
from tensorsyn.synergy.keys import CONDITION, POSTURE, SYNERGY_LOC, SYNERGY_SCALE, SYNERGY_Z
from tensorsyn.synergy.synthetic import synthetic_grasps

CONF = Path(__file__).resolve().parents[1] / "conf"
HAND = instantiate(OmegaConf.load(CONF / "hand/shadow.yaml"))
MODEL_NAMES = ["pca", "ae", "vae", "cvae", "bcgplvm_linear", "bcgplvm_mlp", "bcgplvm_rbf"]
TINY = {"ae": dict(epochs=3), "vae": dict(epochs=3), "cvae": dict(epochs=3), "bcgplvm": dict(epochs=3, pretrain_epochs=3)}


def tiny(name: str, **overrides):
    """The model ``conf/model/<name>.yaml`` describes, with a few epochs."""
    cfg = OmegaConf.merge(OmegaConf.load(CONF / f"model/{name}.yaml"), TINY.get(name.split("_")[0], {}), overrides)
    return instantiate(cfg, hand=HAND)


pytestmark = pytest.mark.usefixtures("one_thread")  # tiny models train faster on one thread


@pytest.fixture(scope="module")
def data():
    return synthetic_grasps(HAND, 200, noise=0.01)


def spearman(a: torch.Tensor, b: torch.Tensor) -> float:
    ranks = torch.stack([a.argsort().argsort(), b.argsort().argsort()]).double()
    return float(torch.corrcoef(ranks)[0, 1])


# ---- conditioner ---------------------------------------------------------------------------------
def test_conditioner_concatenates_in_config_order_and_unsqueezes_scalars(data):
    out = Conditioner(["object_size", "object_shape"])(data.clone())
    expected = torch.cat([data["object_size"][:, None], data["object_shape"]], -1)
    assert torch.equal(out[CONDITION], expected)


def test_conditioner_offset_shifts_one_label(data):
    out = Conditioner(["object_shape", "object_size"], offset={"object_size": -0.5})(data.clone())
    assert torch.equal(out[CONDITION][:, 3], data["object_size"] - 0.5)
    assert torch.equal(out[CONDITION][:, :3], data["object_shape"])


def test_conditioner_missing_key_names_key_and_available_keys(data):
    with pytest.raises(KeyError, match=r"conditioner needs \['object_colour'\].*it has \[.*'object_shape'"):
        Conditioner(["object_colour"])(data.clone())


# ---- shared interface ----------------------------------------------------------------------------
@pytest.mark.parametrize("name", MODEL_NAMES)
def test_modules_have_design_keys_and_match_tensor_api(name, data):
    model = tiny(name).fit(data, seed=0, progress=False)
    cond = [CONDITION] if model.conditioned else []
    assert model.encoder.in_keys == [POSTURE] + cond
    assert model.encoder.out_keys == [SYNERGY_LOC, SYNERGY_SCALE, SYNERGY_Z]
    assert model.decoder.in_keys == [SYNERGY_Z] + cond and model.decoder.out_keys == [POSTURE]
    td = TensorDictSequential(model.conditioner, model.encoder, model.decoder)(data[:7].clone())
    loc, scale, z = model.encode(data["posture"][:7], model.condition_of(data[:7]))
    assert torch.equal(td[SYNERGY_Z], loc) and torch.equal(z, loc)  # eval: z is the mean
    assert torch.allclose(td[POSTURE], model.decode(loc, model.condition_of(data[:7])))
    assert td[POSTURE].shape == (7, HAND.n_joints) and loc.shape == (7, 2)
    if not isinstance(model, VAE):
        assert torch.equal(scale, torch.zeros_like(loc))


def test_unconditioned_encoder_ignores_condition(data):
    model = tiny("vae").fit(data, seed=0, progress=False)
    td = data[:5].clone()
    plain = model.encoder(td.clone())[SYNERGY_LOC]
    td[CONDITION] = torch.randn(5, 4)
    assert torch.equal(model.encoder(td)[SYNERGY_LOC], plain)


def test_vae_encoder_samples_only_when_asked(data):
    model = tiny("vae").fit(data, seed=0, progress=False)
    td = data[:50].clone()
    deterministic = model.encoder(td.clone())
    assert torch.equal(deterministic[SYNERGY_Z], deterministic[SYNERGY_LOC])
    assert (deterministic[SYNERGY_SCALE] >= MIN_SCALE).all()
    with set_interaction_type(InteractionType.RANDOM):
        sampled = model.encoder(td.clone())
    noise = (sampled[SYNERGY_Z] - sampled[SYNERGY_LOC]) / sampled[SYNERGY_SCALE]
    assert 0.5 < noise.std() < 1.5


def test_fit_is_seeded_and_leaves_global_rng_alone(data):
    state = torch.get_rng_state()
    a = tiny("ae").fit(data, seed=3, progress=False).state_dict()
    assert torch.equal(torch.get_rng_state(), state)
    b = tiny("ae").fit(data, seed=3, progress=False).state_dict()
    c = tiny("ae").fit(data, seed=4, progress=False).state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert not torch.equal(a["encoder_net.0.weight"], c["encoder_net.0.weight"])


class RecordingLogger:
    def __init__(self):
        self.calls = []

    def log_scalar(self, name, value, step=None):
        self.calls.append((name, value, step))


def test_fit_logs_every_loss_term_per_epoch(data):
    logger = RecordingLogger()
    tiny("vae", epochs=4).fit(data, seed=0, logger=logger, progress=False)
    names = {name for name, _, _ in logger.calls}
    assert names == {"vae/loss", "vae/reconstruction", "vae/kl"}
    assert [step for name, _, step in logger.calls if name == "vae/loss"] == [0, 1, 2, 3]


def test_postures_are_normalised_internally(data):
    model = tiny("ae").fit(data, seed=0, progress=False)
    centred = data["posture"] - data["posture"].mean(0)
    assert torch.allclose(model.posture_mean, data["posture"].mean(0))
    assert torch.allclose(model.posture_std, centred.pow(2).mean().sqrt().expand(HAND.n_joints))


# ---- PCA -----------------------------------------------------------------------------------------
def test_pca_error_is_the_sum_of_dropped_eigenvalues():
    g = torch.Generator().manual_seed(0)
    posture = torch.randn(300, HAND.n_joints, generator=g) * torch.linspace(0.05, 0.6, HAND.n_joints) + 0.4
    td = TensorDict(posture=posture, batch_size=[300])
    eigenvalues = torch.linalg.eigvalsh(torch.cov(torch.rad2deg(posture).double().T, correction=0))  # ascending
    for k in (1, 2, 5):
        error = reconstruction_error(PCA(HAND, k).fit(td, seed=0, progress=False), td)
        assert error.mse == pytest.approx(float(eigenvalues[:-k].sum()), rel=1e-4)
    full = reconstruction_error(PCA(HAND, HAND.n_joints).fit(td, seed=0, progress=False), td)
    assert full.mse < 1e-6 * float(eigenvalues.sum())


def test_pca_components_are_orthonormal_principal_directions(data):
    model = PCA(HAND, 3).fit(data, seed=0, progress=False)
    w = model.components
    assert torch.allclose(w.T @ w, torch.eye(3), atol=1e-5)
    y = (data["posture"] - model.posture_mean) / model.posture_std
    top = torch.linalg.eigh(torch.cov(y.T, correction=0)).eigenvectors[:, -3:].flip(-1)
    assert torch.allclose((top.T @ w).abs(), torch.eye(3), atol=1e-3)


# ---- autoencoders --------------------------------------------------------------------------------
def test_vae_kl_keeps_reconstruction_error_above_zero_at_full_latent_dim(data):
    full = HAND.n_joints
    def error(cls, kl_weight):
        model = cls(HAND, full, kl_weight=kl_weight, epochs=100).fit(data, seed=0, progress=False)
        return reconstruction_error(model, data).mse

    without_kl = error(VAE, 0.0)
    assert error(VAE, 1.0) > 3 * without_kl > 0
    assert error(CVAE, 1.0) > 3 * without_kl


def test_cvae_decoder_follows_the_object_size_condition():
    """The synthetic postures move by 0.3 * object_size * s: the decoder must learn that offset."""
    td = synthetic_grasps(HAND, 300, size_effect=0.3, seed=0)
    large_row = int(torch.nonzero(td["object_size"] == 1)[0])
    size_effect = (td["posture"] - synthetic_grasps(HAND, 300, size_effect=0.0, seed=0)["posture"])[large_row]
    model = CVAE(HAND, 2, epochs=150).fit(td, seed=0, progress=False)
    shape = torch.tensor([0.0, 1.0, 0.0])
    small, large = (torch.cat([shape, torch.tensor([size])]) for size in (0.0, 1.0))
    z = torch.zeros(2)
    change = model.decode(z, large) - model.decode(z, small)
    assert torch.nn.functional.cosine_similarity(change, size_effect, dim=0) > 0.9
    assert 0.5 < change.norm() / size_effect.norm() < 1.5
    loc_small = model.encode(td["posture"][:1], small)[0]
    loc_large = model.encode(td["posture"][:1], large)[0]
    assert not torch.allclose(loc_small, loc_large)  # the encoder is conditioned too


def test_condition_keys_override_grasp_type_and_grasp_size(data):
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose(overrides=["+model=cvae", "model.condition_keys=[grasp_type,grasp_size]", "model.epochs=2"])
    model = instantiate(cfg.model, hand=HAND).fit(data, seed=0, progress=False)
    assert model.condition_keys == ["grasp_type", "grasp_size"]
    assert model.condition_slices == {"grasp_type": slice(0, 8), "grasp_size": slice(8, 9)}
    assert model.encoder_net[0].in_features == HAND.n_joints + 9
    assert model.decoder_net[0].in_features == 2 + 9


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_every_config_instantiates_with_latent_dim_2(name):
    model = instantiate(OmegaConf.load(CONF / f"model/{name}.yaml"), hand=HAND)
    assert model.latent_dim == 2 and model.name == name
    assert model.condition_keys == (["object_shape", "object_size"] if name == "cvae" else [])


# ---- BC-GP-LVM -----------------------------------------------------------------------------------
def arc_grasps(n: int, seed: int) -> TensorDict:
    """Postures on a 3/4 circle (plus a ripple) in a fixed random 3-D subspace: a 1-D latent that PCA folds."""
    basis = torch.linalg.qr(torch.randn(HAND.n_joints, 3, generator=torch.Generator().manual_seed(0)))[0]
    u = torch.rand(n, generator=torch.Generator().manual_seed(seed))
    theta = 1.5 * torch.pi * u
    points = 0.5 * torch.stack([theta.cos(), theta.sin(), 0.3 * (2 * theta).sin()], -1)
    return TensorDict(posture=points @ basis.T + 0.5, latent=u, batch_size=[n])


@pytest.fixture(scope="module")
def arc():
    return arc_grasps(150, seed=1)


@pytest.mark.parametrize("kind", ["mlp", "rbf"])
def test_bcgplvm_recovers_a_nonlinear_1d_latent(kind, arc):
    model = BCGPLVM(HAND, 1, back_constraint=kind).fit(arc, seed=0, progress=False)
    pca = reconstruction_error(PCA(HAND, 1).fit(arc, seed=0, progress=False), arc)
    error = reconstruction_error(model, arc)
    assert error.mse < 0.01 * pca.mse
    assert abs(spearman(arc["latent"], model.encode(arc["posture"])[0][:, 0])) > 0.99
    held_out = arc_grasps(50, seed=2)  # new postures on the same curve: encode and decode generalise
    assert reconstruction_error(model, held_out).mse < 0.01 * pca.mse
    # decode is the GP posterior mean k(z, X) (K(X, X) + noise I)^-1 Y, with Y the normalised postures
    x = model.train_latent
    y = ((arc["posture"] - model.posture_mean) / model.posture_std).double()
    z = torch.linspace(float(x.min()), float(x.max()), 7, dtype=torch.float64)[:, None]
    mean = model._kernel(z, x) @ torch.linalg.solve(model._kernel(x, x) + model._noise() * torch.eye(len(x)), y)
    expected = mean.float() * model.posture_std + model.posture_mean
    assert torch.allclose(model.decode(z.float()), expected, atol=1e-4)


def test_bcgplvm_linear_back_constraint_beats_pca_on_a_curve(arc):
    model = BCGPLVM(HAND, 1, back_constraint="linear").fit(arc, seed=0, progress=False)
    pca = PCA(HAND, 1).fit(arc, seed=0, progress=False)
    assert reconstruction_error(model, arc).mse < 0.5 * reconstruction_error(pca, arc).mse
    assert isinstance(model.mapping, torch.nn.Linear)


def test_gaussian_nll_gradient_matches_autograd():
    g = torch.Generator().manual_seed(0)
    a = torch.randn(6, 6, dtype=torch.float64, generator=g)
    k = (a @ a.T + 6 * torch.eye(6, dtype=torch.float64)).requires_grad_()
    y = torch.randn(6, 3, dtype=torch.float64, generator=g)
    reference = -torch.distributions.MultivariateNormal(torch.zeros(6, dtype=torch.float64), k).log_prob(y.T).sum()
    value = GaussianNLL.apply(k, y)
    assert torch.allclose(value, reference)
    (grad,) = torch.autograd.grad(value, k)
    (expected,) = torch.autograd.grad(reference, k)
    assert torch.allclose(grad, (expected + expected.T) / 2)


# ---- bad input: clear errors before training -----------------------------------------------------
@pytest.mark.parametrize("latent_dim", [0, -1, HAND.n_joints + 1])
@pytest.mark.parametrize("cls", [PCA, AE, VAE, CVAE, BCGPLVM])
def test_latent_dim_out_of_range(cls, latent_dim):
    with pytest.raises(ValueError, match=rf"latent_dim must be between 1 and the {HAND.n_joints} joints.*got {latent_dim}"):
        cls(HAND, latent_dim)


def test_missing_condition_key_fails_before_training(data):
    model = CVAE(HAND, condition_keys=["grasp_type", "object_weight"])
    with pytest.raises(ValueError, match=r"condition key 'object_weight' is not in the dataset; available keys: \["):
        model.fit(data, seed=0, progress=False)
    assert not model.fitted


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_empty_dataset_fails_before_training(name, data):
    model = tiny(name)
    with pytest.raises(ValueError, match="empty"):
        model.fit(data[:0], seed=0, progress=False)
    assert not model.fitted


def test_wrong_posture_width_and_non_finite_postures(data):
    narrow = TensorDict(posture=data["posture"][:, :20], batch_size=[200])
    with pytest.raises(ValueError, match=r"posture has 20 joints but hand 'shadow' has 24"):
        PCA(HAND).fit(narrow, seed=0)
    bad = data.clone()
    bad["posture"][3, 2] = float("nan")
    with pytest.raises(ValueError, match="non-finite"):
        AE(HAND).fit(bad, seed=0)


def test_unknown_back_constraint_and_untrained_use():
    with pytest.raises(ValueError, match=r"unknown back_constraint 'kernel'; choose one of \('linear', 'mlp', 'rbf'\)"):
        BCGPLVM(HAND, back_constraint="kernel")
    with pytest.raises(RuntimeError, match="not trained"):
        PCA(HAND).decoder


def test_conditioned_model_needs_a_condition(data):
    model = tiny("cvae").fit(data, seed=0, progress=False)
    with pytest.raises(ValueError, match=r"cvae is conditioned on \['object_shape', 'object_size'\]"):
        model.decode(torch.zeros(2))


def test_standardized_grasp_size_condition_is_followed_in_metres(tmp_path):
    """A grasp size in metres (sd ~2 cm) is a tiny network input next to one-hots and N(0, I)
    latents: ``standardize_condition`` z-scores it inside the model, so the decoder follows it as
    the data do (here 5 rad of posture offset per metre along ``s``), and a checkpoint keeps it."""
    td = synthetic_grasps(HAND, 300, size_effect=0.3, seed=0)
    no_size = synthetic_grasps(HAND, 300, size_effect=0.0, seed=0)
    large_row = int(torch.nonzero(td["object_size"] == 1)[0])
    per_metre = (td["posture"] - no_size["posture"])[large_row] / 0.06  # side = 0.02 + 0.06 * object_size
    model = CVAE(HAND, 2, condition_keys=["grasp_size"], epochs=150, standardize_condition=True).fit(td, seed=0, progress=False)
    g = td["grasp_size"]
    assert torch.allclose(model.condition_shift, g.mean().reshape(1)) and torch.allclose(model.condition_scale, g.std(unbiased=False).reshape(1))
    z = torch.zeros(2)
    change = (model.decode(z, torch.tensor([0.075])) - model.decode(z, torch.tensor([0.025]))) / 0.05
    assert torch.nn.functional.cosine_similarity(change, per_metre, dim=0) > 0.9
    assert 0.5 < change.norm() / per_metre.norm() < 1.5
    model.save(tmp_path)
    loaded = load(tmp_path)
    assert loaded.standardize_condition and torch.equal(loaded.decode(z, g[:1]), model.decode(z, g[:1]))
