"""The interface every synergy model shares.

A synergy model maps a posture (radians, the hand's joint order) and optionally a condition vector
to a latent point and back. Subclasses implement four hooks on *normalised* postures
(``_build``, ``_fit``, ``_encode``, ``_decode``); this class owns everything else, so every model
validates its data, normalises, seeds, checkpoints and exposes TensorDict modules the same way.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import torch
from tensordict import TensorDictBase
from tensordict.nn import InteractionType, TensorDictModuleBase, interaction_type
from tensordict.utils import NestedKey
from torch import nn

from tensorsyn.contracts import KeyContract, check_present, check_width
from tensorsyn.data.schema import check_labels
from tensorsyn.data.store import DatasetError
from tensorsyn.synergy._io import CHECKPOINT_NAME, atomic_torch_save
from tensorsyn.synergy.conditioner import Conditioner, check_keys, condition_sizes, condition_tensor
from tensorsyn.synergy.keys import CONDITION, POSTURE, SYNERGY_LOC, SYNERGY_SCALE, SYNERGY_Z

CHECKPOINT_FORMAT = 1
Asked = Mapping[str, tuple[Sequence[str], Sequence[str]]]  # one-hot condition key -> (vocabulary, labels asked)


class UnsupportedFit(DatasetError):
    """A fit that cannot mean anything: too few grasps, or a condition it is asked about has none
    (a :class:`DatasetError`: the launchers print it as one line)."""


@dataclass(frozen=True)
class JointLayout:
    """What a synergy model needs from a hand: its name and joint order (no MJCF, no kinematics)."""

    name: str
    joints: tuple[str, ...]

    @property
    def n_joints(self) -> int:
        return len(self.joints)

    @classmethod
    def of(cls, hand) -> "JointLayout":
        """From a :class:`~tensorsyn.hands.HandSpec` (or anything with ``name`` and ``joints``)."""
        return cls(str(hand.name), tuple(str(j) for j in hand.joints))


class SynergyModel(nn.Module):
    """Base class: ``fit``, tensor ``encode``/``decode``, TensorDict ``encoder``/``decoder``, ``save``.

    Constructor arguments other than ``hand`` are stored under their own names; ``config`` reads
    them back, so a checkpoint can rebuild the model without Hydra's config tree.
    """

    name = "synergy"

    def __init__(self, hand, latent_dim: int, condition_keys: Sequence[str] = (), standardize_condition: bool = False):
        super().__init__()
        self.hand = JointLayout.of(hand)
        n_joints = self.hand.n_joints
        if not 1 <= int(latent_dim) <= n_joints:
            raise ValueError(
                f"latent_dim must be between 1 and the {n_joints} joints of hand {self.hand.name!r}; got {latent_dim}"
            )
        self.latent_dim = int(latent_dim)
        self.condition_keys = [str(k) for k in condition_keys]
        self.dims: dict[str, Any] | None = None  # shapes of the trained tensors; set by fit() / load()
        self.register_buffer("posture_mean", torch.zeros(n_joints))
        self.register_buffer("posture_std", torch.ones(n_joints))
        self.register_buffer("latent_low", torch.zeros(self.latent_dim))  # bounding box of the
        self.register_buffer("latent_high", torch.zeros(self.latent_dim))  # encoded training set
        self.register_buffer("condition_values", torch.zeros(0, 0))  # distinct training conditions
        # standardize_condition: the scalar condition keys (e.g. grasp_size in metres) enter the networks
        # as (value - training mean) / training sd; one-hot keys as they are. Inputs stay in dataset units.
        self.standardize_condition = bool(standardize_condition)
        if self.standardize_condition:
            self.register_buffer("condition_shift", torch.zeros(0))
            self.register_buffer("condition_scale", torch.ones(0))

    # ---- hooks for subclasses, all on normalised postures y = (posture - mean) / std ----------
    def _build(self, n_train: int, condition_dim: int) -> None:
        """Create the trained tensors, whose shapes depend on the data (called by fit and load)."""

    def _fit(self, y: torch.Tensor, c: torch.Tensor | None, *, logger, progress: bool) -> None:
        raise NotImplementedError

    def _encode(self, y: torch.Tensor, c: torch.Tensor | None) -> tuple[torch.Tensor, torch.Tensor | None]:
        """(loc, scale); scale None for a deterministic encoder."""
        raise NotImplementedError

    def _decode(self, z: torch.Tensor, c: torch.Tensor | None) -> torch.Tensor:
        raise NotImplementedError

    # ---- properties ----------------------------------------------------------------------------
    @property
    def conditioned(self) -> bool:
        return bool(self.condition_keys)

    @property
    def fitted(self) -> bool:
        return self.dims is not None

    @property
    def condition_slices(self) -> dict[str, slice]:
        """Where each condition key sits in the condition vector."""
        self._require_fitted()
        slices, start = {}, 0
        for key, width in self.dims["condition_sizes"].items():
            slices[key] = slice(start, start + width)
            start += width
        return slices

    @property
    def config(self) -> dict[str, Any]:
        """Plain-dict config with ``_target_``: ``hydra.utils.instantiate(config, hand=hand)`` rebuilds it."""
        cls = type(self)
        config: dict[str, Any] = {"_target_": f"{cls.__module__}.{cls.__qualname__}"}
        for name in _init_arg_names(cls):
            config[name] = _plain(getattr(self, name))
        return config

    # ---- training ------------------------------------------------------------------------------
    def fit(self, td: TensorDictBase, *, seed: int, logger=None, progress: bool = True,
            asked: Asked | None = None) -> "SynergyModel":
        """Train on a grasp dataset (``posture`` + the condition keys); every check runs before training,
        :meth:`check_support` (enough grasps, a grasp for every ``asked`` condition) included."""
        posture, condition, conditions, dims = self._check_dataset(td)
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(seed)
            self._setup(dims)
            self.condition_values.copy_(conditions)
            try:
                self.check_support(asked)
            except ValueError:
                self.dims = None  # refused: not a trained model
                raise
            mean = posture.mean(0)
            # One scale for all joints keeps the joint-space metric the thesis evaluates (and makes
            # PCA the classical covariance PCA); per-joint standardisation would blow up the noise of
            # nearly constant joints such as the Shadow hand's fixed wrist.
            scale = (posture - mean).pow(2).mean().sqrt().clamp_min(1e-6)
            self.posture_mean.copy_(mean)
            self.posture_std.fill_(scale)
            if self.standardize_condition:
                self._fit_condition_standardization(condition)
            self.train()
            try:
                self._fit((posture - mean) / scale, self._standardized(condition) if self.conditioned else None,
                          logger=logger, progress=progress)
            except BaseException:
                self.dims = None  # a half-trained model must not pass for a trained one
                raise
        self.eval()
        with torch.no_grad():
            loc = self.encode(posture, condition)[0]
        self.latent_low.copy_(loc.min(0).values)
        self.latent_high.copy_(loc.max(0).values)
        return self

    def check_support(self, asked: Asked | None = None) -> None:
        """Raise :class:`UnsupportedFit` when this model's training set cannot mean anything: fewer than
        ``latent_dim + 2`` grasps, or an ``asked`` condition value with no training grasp.

        ``asked`` maps a one-hot condition key to (its vocabulary, the labels the model will be asked
        about), e.g. ``{"grasp_type": (manifest["grasp_types"], ["tripod"])}``; keys the model is not
        conditioned on are ignored. The rule: a one-hot value no training grasp has is refused only when
        it is asked about. The one-hot spans the hand's whole vocabulary, and a dataset generated for a
        subset of it (``dataset.grasp_types=[...]``), or without a type the hand cannot form, is legitimate.
        Runs in :meth:`fit`; call it on a loaded model before asking it about conditions."""
        self._require_fitted()
        n, need = self.dims["n_train"], self.latent_dim + 2
        conditioned = f", conditioned on {self.condition_keys}" if self.conditioned else ""
        if n < need:
            raise UnsupportedFit(f"{self.name} (latent_dim={self.latent_dim}{conditioned}) cannot be fit on {n} "
                                 f"grasp{'s' if n != 1 else ''}: it needs at least {need} (latent_dim + 2)")
        slices = self.condition_slices
        for key, (vocabulary, labels) in dict(asked or {}).items():
            if key not in slices:
                continue
            vocabulary = [str(v) for v in vocabulary]
            width = slices[key].stop - slices[key].start
            if width != len(vocabulary):
                raise ValueError(f"{self.name}: condition {key!r} is a one-hot of width {width}, but its vocabulary "
                                 f"has {len(vocabulary)} labels {vocabulary}")
            check_labels(list(labels), vocabulary, f"the {key} values {self.name} is asked about")
            seen = self.condition_values[:, slices[key]].sum(0) > 0
            missing = [label for label in dict.fromkeys(labels) if not seen[vocabulary.index(label)]]
            if missing:
                have = [v for v, s in zip(vocabulary, seen.tolist()) if s]
                raise UnsupportedFit(f"{self.name} (latent_dim={self.latent_dim}{conditioned}) is asked about "
                                     f"{key}={missing}, with 0 of its {n} training grasps: a condition value the model "
                                     f"is asked about needs at least 1 (one it is not asked about may have none); the "
                                     f"training grasps have {key} {have}")

    def _check_dataset(self, td: TensorDictBase) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, dict[str, Any]]:
        """(postures, conditions, distinct conditions, tensor shapes), or a clear error."""
        if not isinstance(td, TensorDictBase):
            raise TypeError(f"fit() takes a TensorDict grasp dataset, got {type(td).__name__}")
        check_keys(td, [POSTURE], what="key")
        check_keys(td, self.condition_keys)
        if td.batch_dims != 1:
            raise ValueError(f"the dataset must have batch size [n_grasps]; got {list(td.batch_size)}")
        if td.batch_size[0] == 0:
            raise ValueError("the dataset is empty: there is nothing to fit")
        posture = td.get(POSTURE).to(torch.float32)
        if posture.shape[-1] != self.hand.n_joints:
            raise ValueError(
                f"posture has {posture.shape[-1]} joints but hand {self.hand.name!r} has {self.hand.n_joints}"
            )
        condition = condition_tensor(td, self.condition_keys)
        for key, value in ((POSTURE, posture), (CONDITION, condition)):
            if not torch.isfinite(value).all():
                raise ValueError(f"the dataset's {key} has non-finite values")
        conditions = torch.unique(condition, dim=0) if self.conditioned else torch.zeros(0, 0)
        dims = {
            "n_train": int(td.batch_size[0]),
            "condition_sizes": condition_sizes(td, self.condition_keys),
            "n_conditions": len(conditions),
        }
        return posture, condition, conditions, dims

    def _setup(self, dims: dict[str, Any]) -> None:
        self.dims = {"n_train": int(dims["n_train"]), "condition_sizes": dict(dims["condition_sizes"]),
                     "n_conditions": int(dims["n_conditions"])}
        condition_dim = sum(self.dims["condition_sizes"].values())
        self.condition_values = torch.zeros(self.dims["n_conditions"], condition_dim)
        if self.standardize_condition:
            self.condition_shift, self.condition_scale = torch.zeros(condition_dim), torch.ones(condition_dim)
        self._build(self.dims["n_train"], condition_dim)

    def _fit_condition_standardization(self, condition: torch.Tensor) -> None:
        """Training mean and sd of every scalar (width-1) condition key; one-hot keys keep (0, 1)."""
        start = 0
        for width in self.dims["condition_sizes"].values():
            if width == 1:
                column = condition[:, start]
                self.condition_shift[start] = column.mean()
                self.condition_scale[start] = column.std(unbiased=False).clamp_min(1e-6)
            start += width

    def _standardized(self, condition: torch.Tensor) -> torch.Tensor:
        """What the networks see of a condition in dataset units (itself unless ``standardize_condition``)."""
        if not self.standardize_condition:
            return condition
        return (condition - self.condition_shift) / self.condition_scale

    def _require_fitted(self) -> None:
        if not self.fitted:
            raise RuntimeError(f"{self.name} is not trained: call fit() or tensorsyn.synergy.load()")

    # ---- tensor interface (radians in, radians out) --------------------------------------------
    def encode(
        self, posture: torch.Tensor, condition: torch.Tensor | None = None, *, sample: bool = False
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """(loc, scale, z) of ``posture`` [..., n_joints]; z = loc unless ``sample`` (and the model is stochastic)."""
        self._require_fitted()
        c = self._condition(condition, posture.shape[:-1])
        loc, scale = self._encode((posture - self.posture_mean) / self.posture_std, c)
        if scale is None:
            return loc, torch.zeros_like(loc), loc
        return loc, scale, loc + scale * torch.randn_like(loc) if sample else loc

    def decode(self, z: torch.Tensor, condition: torch.Tensor | None = None) -> torch.Tensor:
        """Posture [..., n_joints] (radians) decoded from latent points ``z`` [..., latent_dim]."""
        self._require_fitted()
        return self._decode(z, self._condition(condition, z.shape[:-1])) * self.posture_std + self.posture_mean

    def condition_of(self, td: TensorDictBase, offset: dict[str, float] | None = None) -> torch.Tensor | None:
        """The condition vector of each row of ``td`` (None for an unconditioned model)."""
        return condition_tensor(td, self.condition_keys, offset) if self.conditioned else None

    def _condition(self, condition: torch.Tensor | None, batch_shape: torch.Size) -> torch.Tensor | None:
        if not self.conditioned:
            return None
        if condition is None:
            raise ValueError(f"{self.name} is conditioned on {self.condition_keys}: pass a condition")
        width = sum(self.dims["condition_sizes"].values())
        if condition.shape[-1] != width:
            parts = " + ".join(f"{k} ({n})" for k, n in self.dims["condition_sizes"].items())
            raise ValueError(f"{self.name}: the condition has width {condition.shape[-1]}, but the model was trained "
                             f"on width {width} = {parts}; build it with model.conditioner or model.condition_of(td)")
        return self._standardized(condition.expand(*batch_shape, condition.shape[-1]))

    # ---- TensorDict interface ------------------------------------------------------------------
    @property
    def conditioner(self) -> Conditioner:
        """Writes the ``condition`` this model reads, from the keys it was configured with; a trained
        model's conditioner checks each key's width, its one-hots and its scalars' trained range."""
        if not self.fitted:
            return Conditioner(self.condition_keys)
        return Conditioner(self.condition_keys, sizes=self.dims["condition_sizes"], ranges=self.condition_ranges)

    @property
    def condition_ranges(self) -> dict[str, tuple[float, float]]:
        """(smallest, largest) training value of each scalar condition key (from ``condition_values``)."""
        self._require_fitted()
        if not len(self.condition_values):
            return {}
        return {key: (float(self.condition_values[:, s].min()), float(self.condition_values[:, s].max()))
                for key, s in self.condition_slices.items() if s.stop - s.start == 1}

    @property
    def encoder(self) -> "SynergyEncoder":
        """posture, condition -> (synergy, loc/scale/z); z is sampled under ``set_interaction_type(RANDOM)``.
        A conditioned model's ``condition`` comes from :attr:`conditioner` (chain it first)."""
        self._require_fitted()
        return SynergyEncoder(self)

    @property
    def decoder(self) -> "SynergyDecoder":
        """(synergy, z), condition -> posture. A conditioned model's ``condition`` comes from
        :attr:`conditioner`: ``TensorDictSequential(model.conditioner, model.decoder)``."""
        self._require_fitted()
        return SynergyDecoder(self)

    def _hints(self, keys) -> dict:
        """How to provide each input key of ``keys`` (an encoder's or decoder's ``tensor_keys``)."""
        return {keys.condition: f"chain model.conditioner first: it writes {keys.condition!r} from {self.condition_keys}",
                keys.synergy_z: f"the latent point goes under the nested key {keys.synergy_z}: td[{keys.synergy_z!r}] = "
                                f"z [batch, {self.latent_dim}] (not a flat 'synergy_z')",
                keys.posture: f"{keys.posture!r}: joint angles [batch, {self.hand.n_joints}] in radians"}

    # ---- checkpoint ----------------------------------------------------------------------------
    def checkpoint(self) -> dict[str, Any]:
        """Everything ``load`` needs, as tensors and plain containers only (``weights_only`` loadable).

        ``state_dict`` holds the normalisation (``posture_mean``, ``posture_std``), the distinct
        training conditions (``condition_values``) and the training latent box (``latent_low/high``).
        """
        self._require_fitted()
        return {
            "format": CHECKPOINT_FORMAT,
            "config": self.config,
            "hand": self.hand.name,
            "joints": list(self.hand.joints),
            "dims": {**self.dims, "condition_sizes": dict(self.dims["condition_sizes"])},
            "state_dict": {k: v.detach().cpu().clone() for k, v in self.state_dict().items()},
        }

    def save(self, run_dir: str | Path) -> Path:
        """Write ``<run_dir>/model.pt`` atomically; returns its path."""
        return atomic_torch_save(self.checkpoint(), Path(run_dir) / CHECKPOINT_NAME)


class _SynergyModule(KeyContract, TensorDictModuleBase):
    """Shared by the encoder and decoder: the model, its keys, and the checks of a conditioned model's input."""

    @dataclass
    class _AcceptedKeys:
        posture: NestedKey = POSTURE
        condition: NestedKey = CONDITION
        synergy_loc: NestedKey = SYNERGY_LOC
        synergy_scale: NestedKey = SYNERGY_SCALE
        synergy_z: NestedKey = SYNERGY_Z

    role = ""

    def __init__(self, model: SynergyModel):
        super().__init__()
        self.model = model
        self._init_keys()

    @property
    def _name(self) -> str:
        return f"{self.model.name}.{self.role}"

    def _inputs(self, td: TensorDictBase, key: NestedKey, width: int, what: str):
        """(td[key] of ``width``, the condition or None), after the presence and width checks."""
        keys = self.tensor_keys
        check_present(td, self.in_keys, self._name, self.model._hints(keys))
        value = check_width(td, key, width, what, self._name)
        if not self.model.conditioned:
            return value, None
        sizes = self.model.dims["condition_sizes"]
        parts = " + ".join(f"{k} ({n})" for k, n in sizes.items())
        return value, check_width(td, keys.condition, sum(sizes.values()), f"the condition vector {parts}", self._name)


class SynergyEncoder(_SynergyModule):
    """TensorDict module: posture (+ condition) -> synergy loc, scale and z (sampled under RANDOM interaction)."""

    role = "encoder"

    def _keys_in_out(self):
        k = self.tensor_keys
        return [k.posture, *([k.condition] if self.model.conditioned else [])], [k.synergy_loc, k.synergy_scale, k.synergy_z]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        k = self.tensor_keys
        posture, condition = self._inputs(tensordict, k.posture, self.model.hand.n_joints, "joint angles, radians")
        loc, scale, z = self.model.encode(posture, condition, sample=interaction_type() == InteractionType.RANDOM)
        return tensordict.set(k.synergy_loc, loc).set(k.synergy_scale, scale).set(k.synergy_z, z)


class SynergyDecoder(_SynergyModule):
    """TensorDict module: synergy z (+ condition) -> posture (radians)."""

    role = "decoder"

    def _keys_in_out(self):
        k = self.tensor_keys
        return [k.synergy_z, *([k.condition] if self.model.conditioned else [])], [k.posture]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        k = self.tensor_keys
        z, condition = self._inputs(tensordict, k.synergy_z, self.model.latent_dim, "latent point")
        return tensordict.set(k.posture, self.model.decode(z, condition))


def _init_arg_names(cls: type) -> list[str]:
    """Constructor argument names, minus ``hand``; followed up the MRO while an ``__init__`` forwards ``**kwargs``."""
    names: list[str] = []
    for klass in cls.__mro__:
        if "__init__" not in vars(klass):
            continue
        params = inspect.signature(klass.__init__).parameters.values()
        for p in params:
            if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY) and p.name not in ("self", "hand", *names):
                names.append(p.name)
        if not any(p.kind == p.VAR_KEYWORD for p in params):
            return names
    return names


def _plain(value):
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    return value
