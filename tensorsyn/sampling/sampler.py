"""The 6-DoF grasp sampler: a chain of cVAE stages, each a TensorDictModule (thesis 5.1.2).

One definition covers every model of chapter 5; ``stages`` (config) says which parts each cVAE
generates and which keys condition it:

* Model 1: one stage ``[posture, position, rotation] | Gt, Gs, Ot, Os``;
* Model 2: ``posture | Gt, Gs, Ot, Os`` then ``[position, rotation] | Gt, Gs, Ot, Os``;
* Model 3 (the cascade): ``posture | Gt, Gs, Ot``, ``position | Gc, ...``, ``rotation | Gpos, Gc, ...``;
* Table 5.4's variants change the position/rotation stages' condition lists; Table 5.3 the
  ``rotation_head`` (vmf / nn).

Keys (docs/design.md): ``grasp_type`` (Gt, one-hot), ``grasp_size`` (Gs, m), ``object_type`` (Ot, one-hot
over the training objects), ``object_grasp_size`` (Os, m), ``posture`` (Gc), ``position`` (Gpos, hand
frame, m), ``rotation`` (Grot). Every key is normalised inside: postures by the training mean and
one overall scale, positions into the unit sphere (thesis 5.2.2), sizes standardised.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Mapping, Sequence

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn

from tensorsyn.data import schema
from tensorsyn.sampling.cvae import ROTATION, PartsCVAE
from tensorsyn.sampling.keys import OBJECT_TYPE
from tensorsyn.rotations import canonical
from tensorsyn.synergy._io import atomic_torch_save
from tensorsyn.synergy.base import CHECKPOINT_FORMAT
from tensorsyn.synergy.training import optimize

PARTS = {schema.POSTURE: None, schema.POSITION: 3, ROTATION: 4}
SCALARS = (schema.GRASP_SIZE, schema.OBJECT_GRASP_SIZE)
ONE_HOTS = (schema.GRASP_TYPE, OBJECT_TYPE)
CHECKPOINT = "sampler.pt"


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


class _Stage(nn.Module):
    """Tensor adapter: condition tensors (raw units) -> parts (raw units), sampling z from the prior."""

    def __init__(self, sampler: "GraspSampler", name: str):
        super().__init__()
        self.sampler, self.name = sampler, name

    def forward(self, *conditions):
        s = self.sampler
        spec = s.stages[self.name]
        c = torch.cat([s.norm[k](v.to(torch.float32).reshape(len(v), -1)) for k, v in zip(spec["condition"], conditions)], -1)
        out = s.nets[self.name].sample(c, s.generator)
        return tuple(out[t] if t == ROTATION else s.norm[t].inverse(out[t]) for t in spec["targets"])


class GraspSampler(nn.Module):
    """Stages of cVAEs over (posture, position, rotation), conditioned per ``stages``; fit, sample, save."""

    def __init__(self, hand, stages: Mapping[str, Mapping[str, Sequence[str]]], rotation_head: str = "vmf",
                 latent_dim: int = 4, hidden: Sequence[int] = (64, 64), epochs: int = 200, batch_size: int = 128,
                 lr: float = 1e-3, kl_weight: float = 0.05, test_offsets: Mapping[str, float] | None = None):
        super().__init__()
        self.joints = [str(j) for j in hand.joints]  # hydra passes ``hand`` as a structured config: fields only
        self.n_joints = len(self.joints)
        self.hand_name = str(hand.name)
        self.grasp_type_vocabulary = [str(t) for t in hand.grasp_types]  # the one-hot order of the hand's datasets
        self.stages = {str(n): {"targets": [str(t) for t in s["targets"]], "condition": [str(c) for c in s["condition"]]}
                       for n, s in dict(stages).items()}
        self.rotation_head, self.latent_dim, self.hidden = str(rotation_head), int(latent_dim), [int(h) for h in hidden]
        self.epochs, self.batch_size, self.lr, self.kl_weight = int(epochs), int(batch_size), float(lr), float(kl_weight)
        # Test-time sizes from the side size s to grasp (thesis 5.2.2): Gs = s - 0.5 cm, Os = s + 1.0 cm.
        self.test_offsets = dict(test_offsets or {schema.GRASP_SIZE: -0.005, schema.OBJECT_GRASP_SIZE: 0.01})
        self._check_stages()
        self.generator: torch.Generator | None = None
        self.norm = nn.ModuleDict()
        self.nets = nn.ModuleDict()
        self.info: dict = {}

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

    def _width(self, key: str, td: TensorDictBase) -> int:
        v = td.get(key)
        return 1 if v.ndim == 1 else v.shape[-1]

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
                     "n_train": len(td)}
        return self

    # ---- TensorDict interface ------------------------------------------------------------------
    def stage(self, name: str) -> TensorDictModule:
        """One stage as a module: its condition keys -> its target keys (e.g. ``position``)."""
        s = self.stages[name]
        return TensorDictModule(_Stage(self, name), in_keys=list(s["condition"]), out_keys=list(s["targets"]))

    @property
    def module(self) -> TensorDictSequential:
        """All stages in order: Gt, Gs, Ot, Os -> posture, position, rotation."""
        return TensorDictSequential(*[self.stage(n) for n in self.stages])

    def condition(self, grasp_type: str | Sequence[str], obj: str | Sequence[str], side_size, n: int | None = None) -> TensorDict:
        """Test-time conditions for grasping a side of size ``side_size`` (m): Gs, Os by ``test_offsets``.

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
        return TensorDict({schema.GRASP_TYPE: gt, OBJECT_TYPE: ot.float(), schema.SIDE_SIZE: side,
                           schema.GRASP_SIZE: side + self.test_offsets[schema.GRASP_SIZE],
                           schema.OBJECT_GRASP_SIZE: side + self.test_offsets[schema.OBJECT_GRASP_SIZE]},
                          batch_size=[len(types)])

    @torch.no_grad()
    def sample(self, td: TensorDictBase, generator: torch.Generator | None = None) -> TensorDictBase:
        """Complete grasps (posture, object position and rotation in the hand frame) for condition rows."""
        self.generator = generator
        try:
            return self.module(td)
        finally:
            self.generator = None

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
