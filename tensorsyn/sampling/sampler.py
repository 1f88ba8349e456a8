"""The 6-DoF grasp sampler: a chain of cVAE stages, each a TensorDictModule (thesis 5.1.2).

One definition covers every model of chapter 5; ``stages`` (config) says which parts each cVAE
generates and which keys condition it:

* Model 1: one stage ``[posture, position, rotation] | Gt, Gs, Ot, Os``;
* Model 2: ``posture | Gt, Gs, Ot, Os`` then ``[position, rotation] | Gt, Gs, Ot, Os``;
* Model 3 (the cascade): ``posture | Gt, Gs, Ot``, ``position | Gc, ...``, ``rotation | Gpos, Gc, ...``;
* Table 5.4's variants change the position/rotation stages' condition lists; Table 5.3 the
  ``rotation_head`` (vmf / nn).

Keys (docs/design.md): ``grasp_type`` (Gt, one-hot), ``grasp_size`` (Gs, m), ``object_type`` (Ot, one-hot
over the training objects), ``object_grasp_size`` (Os, m), ``posture`` (Gc, rad), ``position`` (Gpos, hand
frame, m), ``rotation`` (Grot, unit quaternion). Every key is normalised inside: postures by the training
mean and one overall scale, positions into the unit sphere (thesis 5.2.2), sizes standardised.

The sampler and each stage are TensorDict modules with a key contract (:mod:`tensorsyn.contracts`):
``set_keys(position=("grasp", "p"))`` remaps a key, ``in_keys`` / ``out_keys`` are complete, and each
input is checked at the boundary (width, one-hot rows, metres, unit quaternions). The random draws
come from the ``generator`` argument of the call (the global torch RNG when it is None), so the same
seeded generator gives the same grasps.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from pathlib import Path
from typing import Mapping, Sequence

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey
from torch import nn

from tensorsyn.contracts import KeyContract, check_one_hot, check_present, check_range, check_width
from tensorsyn.data import schema
from tensorsyn.sampling import vmf
from tensorsyn.sampling.cvae import ROTATION, PartsCVAE
from tensorsyn.sampling.keys import OBJECT_TYPE
from tensorsyn.rotations import canonical
from tensorsyn.synergy._io import atomic_torch_save
from tensorsyn.synergy.base import CHECKPOINT_FORMAT
from tensorsyn.synergy.nets import gaussian_posterior
from tensorsyn.synergy.training import optimize

PARTS = {schema.POSTURE: None, schema.POSITION: 3, ROTATION: 4}
SCALARS = (schema.GRASP_SIZE, schema.OBJECT_GRASP_SIZE)
ONE_HOTS = (schema.GRASP_TYPE, OBJECT_TYPE)
CHECKPOINT = "sampler.pt"
# Test-time sizes Gs, Os from the side size s to grasp (thesis 5.2.2): offsets added to s. "thesis" is
# the thesis' constants (g_s = s - 0.5 cm, o_s = s + 1.0 cm: its own hand's tip distance relative to
# the side); "data" (default) the training data's own relation per grasp type (data_offsets); a
# mapping gives other constants.
THESIS_OFFSETS = {schema.GRASP_SIZE: -0.005, schema.OBJECT_GRASP_SIZE: 0.01}
OFFSET_RULES = ("data", "thesis")
# Plausible ranges of the metric inputs: a value outside them is in another unit, not an extrapolation.
SIZE_RANGE_M = (0.0, 0.3)  # grasp and object grasp sizes: a hand's aperture; 2-8 would be centimetres
POSITION_RANGE_M = (-1.0, 1.0)  # the object in the hand frame, per coordinate
POSTURE_RANGE_RAD = (-2 * math.pi, 2 * math.pi)  # joint angles; tens of units would be degrees
QUATERNION_TOLERANCE = 1e-3
MEANING = {schema.GRASP_TYPE: "one-hot over the hand's grasp types", OBJECT_TYPE: "one-hot over the training objects",
           schema.POSTURE: "joint angles, rad", schema.POSITION: "object position in the hand frame, m",
           ROTATION: "unit quaternion (w, x, y, z)"}
CONDITION_HINT = "GraspSampler.condition(grasp_type, object, side_size) builds the conditions"


@dataclasses.dataclass
class _SamplerKeys:
    """The keys the sampler reads and writes; a field per part or condition name of ``stages``."""

    grasp_type: NestedKey = schema.GRASP_TYPE
    grasp_size: NestedKey = schema.GRASP_SIZE
    object_type: NestedKey = OBJECT_TYPE
    object_grasp_size: NestedKey = schema.OBJECT_GRASP_SIZE
    posture: NestedKey = schema.POSTURE
    position: NestedKey = schema.POSITION
    rotation: NestedKey = ROTATION


def check_offsets(rule) -> str | dict[str, float]:
    """``test_offsets`` as "data", "thesis" or {grasp_size: m, object_grasp_size: m}; else a ValueError."""
    if isinstance(rule, str):
        if rule not in OFFSET_RULES:
            raise ValueError(f"sampler.test_offsets={rule!r}: expected one of {OFFSET_RULES} or a mapping {list(SCALARS)}")
        return rule
    rule = {str(k): float(v) for k, v in dict(rule).items()}
    if sorted(rule) != sorted(SCALARS):
        raise ValueError(f"sampler.test_offsets: a mapping needs exactly the keys {list(SCALARS)}, got {sorted(rule)}")
    return rule


def data_offsets(td: TensorDictBase, grasp_types: Sequence[str], vocabulary: Sequence[str]) -> dict[str, dict[str, float]]:
    """Per grasp type, the median of grasp_size - side and object_grasp_size - side (m) over ``td``:
    the data's own test-time offsets (its hand's tip distance relative to the side it grasps)."""
    kind = td.get(schema.GRASP_TYPE).argmax(-1)
    side = td.get(schema.SIDE_SIZE).double()
    out = {}
    for t in grasp_types:
        rows = kind == list(vocabulary).index(t)
        if rows.any():
            out[str(t)] = {k: float((td.get(k).double()[rows] - side[rows]).median()) for k in SCALARS}
    return out


class _Normaliser(nn.Module):
    """x -> (x - shift) / scale for one key; fitted on the training data."""

    def __init__(self, width: int):
        super().__init__()
        self.register_buffer("shift", torch.zeros(width))
        self.register_buffer("scale", torch.ones(1))

    def fit(self, key: str, x: torch.Tensor) -> None:
        if key in ONE_HOTS or key == ROTATION:
            return
        self.shift.copy_(x.mean(0))
        if key == schema.POSITION:  # into the unit sphere
            self.scale.fill_(float((x - self.shift).norm(dim=-1).max().clamp(min=1e-6)))
        else:
            self.scale.fill_(float((x - self.shift).pow(2).mean().sqrt().clamp(min=1e-6)))

    def forward(self, x):
        return (x - self.shift) / self.scale

    def inverse(self, y):
        return y * self.scale + self.shift


class SamplerStage(KeyContract, TensorDictModuleBase):
    """One stage as a TensorDict module: its condition keys (raw units) -> its parts (raw units), z drawn
    from the prior with the call's ``generator``. Built by :meth:`GraspSampler.stage` with the
    sampler's keys; ``set_keys`` remaps this stage only."""

    _AcceptedKeys = _SamplerKeys

    def __init__(self, sampler: "GraspSampler", name: str):
        super().__init__()
        self.sampler, self.name = sampler, name
        self._init_keys(dataclasses.replace(sampler.tensor_keys))

    def _keys_in_out(self):
        spec = self.sampler.stages[self.name]
        return ([getattr(self.tensor_keys, c) for c in spec["condition"]],
                [getattr(self.tensor_keys, t) for t in spec["targets"]])

    def forward(self, tensordict: TensorDictBase, generator: torch.Generator | None = None) -> TensorDictBase:
        s = self.sampler
        spec = s.stages[self.name]
        conditions = s.check_inputs(tensordict, spec["condition"], self.tensor_keys, f"sampler stage {self.name!r}")
        c = torch.cat([s.norm[k](v.to(torch.float32).reshape(len(v), -1)) for k, v in zip(spec["condition"], conditions)], -1)
        out = s.nets[self.name].sample(c, generator)
        for t in spec["targets"]:
            tensordict.set(getattr(self.tensor_keys, t), out[t] if t == ROTATION else s.norm[t].inverse(out[t]))
        return tensordict


class GraspSampler(KeyContract, TensorDictModuleBase):
    """Stages of cVAEs over (posture, position, rotation), conditioned per ``stages``; fit, sample, save.

    As a TensorDict module it reads the first stages' conditions (``in_keys``) and writes the three
    parts (``out_keys``); ``sampler(td, generator=g)`` is :meth:`sample`.
    """

    _AcceptedKeys = _SamplerKeys

    def __init__(self, hand, stages: Mapping[str, Mapping[str, Sequence[str]]], rotation_head: str = "vmf",
                 latent_dim: int = 4, hidden: Sequence[int] = (64, 64), epochs: int = 200, batch_size: int = 128,
                 lr: float = 1e-3, kl_weight: float = 0.05, test_offsets: str | Mapping[str, float] = "data"):
        super().__init__()
        self.joints = [str(j) for j in hand.joints]  # hydra passes ``hand`` as a structured config: fields only
        self.n_joints = len(self.joints)
        self.hand_name = str(hand.name)
        self.grasp_type_vocabulary = [str(t) for t in hand.grasp_types]  # the one-hot order of the hand's datasets
        self.stages = {str(n): {"targets": [str(t) for t in s["targets"]], "condition": [str(c) for c in s["condition"]]}
                       for n, s in dict(stages).items()}
        self.rotation_head, self.latent_dim, self.hidden = str(rotation_head), int(latent_dim), [int(h) for h in hidden]
        self.epochs, self.batch_size, self.lr, self.kl_weight = int(epochs), int(batch_size), float(lr), float(kl_weight)
        self.test_offsets = check_offsets(test_offsets)
        self._check_stages()
        self.norm = nn.ModuleDict()
        self.nets = nn.ModuleDict()
        self.info: dict = {}
        self._init_keys()

    def _keys_in_out(self):
        produced = [t for s in self.stages.values() for t in s["targets"]]
        needed = list(dict.fromkeys(c for s in self.stages.values() for c in s["condition"] if c not in produced))
        return [getattr(self.tensor_keys, k) for k in needed], [getattr(self.tensor_keys, t) for t in produced]

    def _check_stages(self) -> None:
        produced: list[str] = []
        known = set(PARTS) | set(SCALARS) | set(ONE_HOTS)
        for name, s in self.stages.items():
            for t in s["targets"]:
                if t not in PARTS:
                    raise ValueError(f"sampler stage {name!r}: target {t!r} is not one of {list(PARTS)}")
                if t in produced:
                    raise ValueError(f"sampler stage {name!r}: target {t!r} is produced twice")
            for c in s["condition"]:
                if c not in known:
                    raise ValueError(f"sampler stage {name!r}: condition {c!r} is not one of {sorted(known)}")
                if c in PARTS and c not in produced:
                    raise ValueError(f"sampler stage {name!r}: condition {c!r} is not produced by an earlier stage")
            produced += s["targets"]
        if sorted(produced) != sorted(PARTS):
            raise ValueError(f"sampler stages produce {produced}; a complete grasp needs {list(PARTS)}")

    def check_inputs(self, td: TensorDictBase, names: Sequence[str], keys: _SamplerKeys, module: str) -> list[torch.Tensor]:
        """The inputs ``names`` (condition names) read from ``td`` under ``keys``, each checked: present, the
        trained width, one-hot rows, sizes and positions in metres, postures in radians, unit quaternions."""
        if not self.nets:
            raise RuntimeError(f"{module}: the sampler is not trained; call fit(...) or load_sampler(run_dir, hand)")
        produced = {t: n for n, s in self.stages.items() for t in s["targets"]}
        check_present(td, [getattr(keys, k) for k in names], module,
                      {getattr(keys, k): f"{k!r} is written by stage {produced[k]!r}" if k in produced else CONDITION_HINT
                       for k in names})
        values = []
        for k in names:
            key = getattr(keys, k)
            if k in SCALARS:
                v = td.get(key)
                if tuple(v.shape) not in {tuple(td.batch_size), (*td.batch_size, 1)}:
                    raise ValueError(f"{module}: {key!r} ({k}, m) has shape {list(v.shape)}; expected "
                                     f"{list(td.batch_size)}: one size per row")
                check_range(td, key, *SIZE_RANGE_M, "m", module, hint="sizes are in metres; 2-8 would be centimetres")
            else:
                v = check_width(td, key, int(self.norm[k].shift.numel()), MEANING[k], module)
                if k in ONE_HOTS:
                    check_one_hot(td, key, module, vocabulary=self.grasp_type_vocabulary if k == schema.GRASP_TYPE
                                  else self.info.get("objects"))
                elif k == schema.POSITION:
                    check_range(td, key, *POSITION_RANGE_M, "m", module,
                                hint="positions are in metres in the hand frame, per coordinate")
                elif k == schema.POSTURE:
                    check_range(td, key, *POSTURE_RANGE_RAD, "rad", module, hint="joint angles are in radians")
                elif k == ROTATION:
                    check_range(td, key, 1 - QUATERNION_TOLERANCE, 1 + QUATERNION_TOLERANCE, "", module,
                                value=v.norm(dim=-1), what="quaternion norms",
                                hint="a rotation is a unit quaternion (w, x, y, z); a zero quaternion is no rotation")
            values.append(v)
        return values

    # ---- training -----------------------------------------------------------------------------
    def fit(self, td: TensorDictBase, object_names: Sequence[str], grasp_types: Sequence[str], *, seed: int,
            logger=None, progress: bool = True) -> "GraspSampler":
        """Train every stage on successful grasps (teacher forcing: true parts as conditions)."""
        if len(td) == 0:
            raise ValueError("sampler: no training grasps (the generation produced no successful grasp)")
        keys = sorted({k for s in self.stages.values() for k in s["targets"] + s["condition"]})
        missing = [k for k in keys if k not in td.keys()]
        if missing:
            raise ValueError(f"sampler: the training data lacks {missing}; it has {sorted(td.keys())}")
        td = td.clone()
        td.set(ROTATION, canonical(td.get(ROTATION).double()).float())
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(seed)
            for k in keys:
                x = td.get(k).float().reshape(len(td), -1)
                self.norm[k] = _Normaliser(x.shape[-1])
                self.norm[k].fit(k, x)
            data = {k: self.norm[k](td.get(k).float().reshape(len(td), -1)) for k in keys}
            for name, s in self.stages.items():
                c_dim = sum(data[k].shape[-1] for k in s["condition"])
                net = PartsCVAE({t: data[t].shape[-1] for t in s["targets"]}, c_dim, self.latent_dim, self.hidden,
                                self.rotation_head, self.kl_weight)
                self.nets[name] = net
                c = torch.cat([data[k] for k in s["condition"]], -1) if s["condition"] else torch.zeros(len(td), 0)
                optimize(net.parameters(), lambda rows: net.loss({t: data[t][rows] for t in s["targets"]}, c[rows]),
                         len(td), epochs=self.epochs, batch_size=self.batch_size, lr=self.lr,
                         name=f"sampler/{name}", logger=logger, progress=progress)
                net.eval()
        side = td.get(schema.SIDE_SIZE)
        oid = td.get(OBJECT_TYPE).argmax(-1)
        self.info = {"objects": [str(o) for o in object_names], "grasp_types": [str(t) for t in grasp_types],
                     "side_range": {str(o): [float(side[oid == i].min()), float(side[oid == i].max())]
                                    for i, o in enumerate(object_names) if (oid == i).any()},
                     "n_train": len(td),
                     "data_offsets": data_offsets(td, grasp_types, self.grasp_type_vocabulary)}
        return self

    def offsets(self, grasp_types: Sequence[str]) -> dict[str, torch.Tensor]:
        """[B] test-time offsets (m) of Gs and Os for each row's grasp type, by ``test_offsets``."""
        rule = self.test_offsets
        if rule == "data":
            known = self.info.get("data_offsets", {})
            missing = sorted(set(grasp_types) - set(known))
            if missing:
                raise ValueError(f"test_offsets=data: no training grasps of type {missing} to take offsets from; "
                                 f"the data has {sorted(known)}")
            return {k: torch.tensor([known[t][k] for t in grasp_types], dtype=torch.float32) for k in SCALARS}
        constants = THESIS_OFFSETS if rule == "thesis" else rule
        return {k: torch.full((len(grasp_types),), constants[k], dtype=torch.float32) for k in SCALARS}

    # ---- TensorDict interface ------------------------------------------------------------------
    def stage(self, name: str) -> SamplerStage:
        """One stage as a module: its condition keys -> its target keys (e.g. ``position``), under the
        sampler's current keys."""
        if name not in self.stages:
            raise KeyError(f"no sampler stage {name!r}; the stages are {list(self.stages)}")
        return SamplerStage(self, name)

    def forward(self, tensordict: TensorDictBase, generator: torch.Generator | None = None) -> TensorDictBase:
        """All stages in order (Gt, Gs, Ot, Os -> posture, position, rotation), writing into ``tensordict``;
        every draw comes from ``generator`` (the global torch RNG when None)."""
        check_present(tensordict, self.in_keys, "GraspSampler", dict.fromkeys(self.in_keys, CONDITION_HINT))
        for name in self.stages:
            tensordict = self.stage(name)(tensordict, generator=generator)
        return tensordict

    def condition(self, grasp_type: str | Sequence[str], obj: str | Sequence[str], side_size, n: int | None = None) -> TensorDict:
        """Test-time conditions for grasping a side of size ``side_size`` (m): Gs, Os by :meth:`offsets`.

        Raises for an unknown grasp type or object; warns, naming the trained range, when a side size
        lies outside what the object was trained on (the model would extrapolate).
        """
        types = [grasp_type] * (n or 1) if isinstance(grasp_type, str) else list(grasp_type)
        objs = [obj] * len(types) if isinstance(obj, str) else list(obj)
        side = torch.as_tensor(side_size, dtype=torch.float32).expand(len(types)).clone()
        for t in set(types):
            if t not in self.info["grasp_types"]:
                raise ValueError(f"unknown grasp type {t!r}; this sampler was trained on {self.info['grasp_types']}")
        for o in set(objs):
            if o not in self.info["objects"]:
                raise ValueError(f"unknown object {o!r}; this sampler was trained on {self.info['objects']}")
        for o in set(objs):
            lo, hi = self.info["side_range"].get(o, (float("nan"),) * 2)
            s = side[[k for k, x in enumerate(objs) if x == o]]
            if not (s.min() >= lo - 1e-6 and s.max() <= hi + 1e-6):
                asked = f"{float(s.min()) * 100:.2f}" + (f"-{float(s.max()) * 100:.2f}" if s.max() > s.min() else "")
                warnings.warn(f"side size {asked} cm for object {o!r} "
                              f"is outside the trained range {lo * 100:.2f}-{hi * 100:.2f} cm: the sampler extrapolates")
        gt = schema.one_hot(types, self.grasp_type_vocabulary, f"grasp types of hand {self.hand_name!r}")
        ot = torch.nn.functional.one_hot(torch.tensor([self.info["objects"].index(o) for o in objs]), len(self.info["objects"]))
        offsets = self.offsets(types)
        return TensorDict({schema.GRASP_TYPE: gt, OBJECT_TYPE: ot.float(), schema.SIDE_SIZE: side,
                           **{k: side + offsets[k] for k in SCALARS}}, batch_size=[len(types)])

    @torch.no_grad()
    def sample(self, td: TensorDictBase, generator: torch.Generator | None = None) -> TensorDictBase:
        """Complete grasps (posture, object position and rotation in the hand frame) for condition rows,
        written into ``td``; the same seeded ``generator`` gives the same grasps (None: the global RNG)."""
        return self(td, generator=generator)

    @torch.no_grad()
    def rotation_diagnosis(self, td: TensorDictBase, generator: torch.Generator, rows: int = 1000) -> dict:
        """Whether the rotation stage uses its latent, measured on (up to ``rows`` of) the training grasps:
        ``kl_per_dim`` (nats, the posterior's KL to N(0, I) per latent dimension; ~0 = unused), the
        rotation angle (deg, median) between the decoded mean rotations of two prior draws of z
        (``latent_move_deg``) and of z and z + 1 along each dimension (``latent_move_per_dim_deg``),
        the vMF head's concentration ``kappa`` (median, quartiles) and the median angle of a vMF
        sample from its mean (``sample_spread_deg``)."""
        name = next(n for n, s in self.stages.items() if ROTATION in s["targets"])
        spec, net = self.stages[name], self.nets[name]
        td = td[torch.randperm(len(td), generator=generator)[:rows]]
        data = {k: self.norm[k](td.get(k).float().reshape(len(td), -1)) for k in spec["targets"] + spec["condition"]}
        data[ROTATION] = canonical(td.get(ROTATION).double()).float()
        c = torch.cat([data[k] for k in spec["condition"]], -1) if spec["condition"] else torch.zeros(len(td), 0)
        x = torch.cat([data[t] for t in spec["targets"]], -1)
        loc, scale = gaussian_posterior(net.encoder(torch.cat([x, c], -1)))
        kl = (0.5 * (loc.pow(2) + scale.pow(2) - 1) - scale.log()).mean(0)
        angle = lambda a, b: torch.rad2deg(2 * (a * b).sum(-1).abs().clamp(max=1).acos())
        z = torch.randn(len(td), self.latent_dim, generator=generator)
        mean = net.decode(z, c)
        other = net.decode(torch.randn(len(td), self.latent_dim, generator=generator), c)[ROTATION]
        per_dim = [float(angle(mean[ROTATION], net.decode(z + torch.eye(self.latent_dim)[d], c)[ROTATION]).median())
                   for d in range(self.latent_dim)]
        out = {"stage": name, "head": self.rotation_head, "rows": len(td), "kl_per_dim": [float(v) for v in kl],
               "latent_move_deg": float(angle(mean[ROTATION], other).median()), "latent_move_per_dim_deg": per_dim}
        if self.rotation_head == "vmf":
            kappa = mean["kappa"]
            drawn = vmf.sample(mean[ROTATION].double(), kappa.double(), generator)
            out.update(kappa={"median": float(kappa.median()), "q25": float(kappa.quantile(0.25)),
                              "q75": float(kappa.quantile(0.75))},
                       sample_spread_deg=float(angle(drawn, mean[ROTATION].double()).median()))
        return out

    # ---- checkpoint ----------------------------------------------------------------------------
    def config(self) -> dict:
        return {"stages": self.stages, "rotation_head": self.rotation_head, "latent_dim": self.latent_dim,
                "hidden": self.hidden, "epochs": self.epochs, "batch_size": self.batch_size, "lr": self.lr,
                "kl_weight": self.kl_weight, "test_offsets": self.test_offsets}

    def save(self, run_dir: str | Path) -> Path:
        widths = {k: int(m.shift.numel()) for k, m in self.norm.items()}
        payload = {"format": CHECKPOINT_FORMAT, "config": self.config(), "hand": self.hand_name, "joints": self.joints,
                   "state_dict": {k: v.detach().cpu().clone() for k, v in self.state_dict().items()},
                   "info": self.info, "widths": widths, "grasp_types": self.grasp_type_vocabulary}
        return atomic_torch_save(payload, Path(run_dir) / CHECKPOINT)


def load_sampler(run_dir: str | Path, hand) -> GraspSampler:
    """A trained sampler from ``<run_dir>/sampler.pt`` (``weights_only``)."""
    path = Path(run_dir) / CHECKPOINT
    payload = torch.load(path, map_location="cpu", weights_only=True)
    if payload.get("format") != CHECKPOINT_FORMAT:
        raise ValueError(f"{path}: checkpoint format {payload.get('format')!r}, expected {CHECKPOINT_FORMAT}")
    if payload["hand"] != hand.name or payload["joints"] != list(hand.joints):
        raise ValueError(f"{path}: sampler trained for hand {payload['hand']!r} with joints {payload['joints']}, "
                         f"not hand {hand.name!r} with joints {list(hand.joints)}")
    model = GraspSampler(hand, **payload["config"])
    if payload["grasp_types"] != model.grasp_type_vocabulary:
        raise ValueError(f"{run_dir}: sampler trained with grasp types {payload['grasp_types']}, but hand "
                         f"{hand.name!r} now declares {model.grasp_type_vocabulary}")
    widths = payload["widths"]
    for k, w in widths.items():
        model.norm[k] = _Normaliser(w)
    for name, s in model.stages.items():
        c_dim = sum(widths[k] for k in s["condition"])
        model.nets[name] = PartsCVAE({t: widths[t] for t in s["targets"]}, c_dim, model.latent_dim, model.hidden,
                                     model.rotation_head, model.kl_weight)
    model.load_state_dict(payload["state_dict"])
    model.info = payload["info"]
    return model.eval()
