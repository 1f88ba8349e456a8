"""The trajectory variants of the experiment: synergy models trained in-process from their
``conf/model/*.yaml`` configs, the joint-interpolation baseline, and decode-condition shifts."""

from __future__ import annotations

import logging
import time
from typing import Any, Mapping, Sequence

from hydra.utils import instantiate
from tensordict import TensorDictBase

from tensorsyn.synergy import SynergyModel
from tensorsyn.synergy.evaluation import evaluate

log = logging.getLogger(__name__)

JOINT = "joint"  # the joint-space interpolation baseline: no model


def train_models(names: Sequence[str], model_cfgs: Mapping[str, Any], hand, td: TensorDictBase, *, seed: int,
                 logger=None, progress: bool = True) -> dict[str, SynergyModel | None]:
    """name -> trained model (``None`` for ``joint``), each built with ``instantiate(cfg, hand=hand)``."""
    unknown = [n for n in names if n != JOINT and n not in model_cfgs]
    if unknown:
        raise ValueError(f"regrasp.models: {unknown} have no config under `models` (have {sorted(model_cfgs)} and {JOINT!r})")
    out = {}
    for name in names:
        if name == JOINT:
            out[name] = None
            continue
        model = instantiate(model_cfgs[name], hand=hand)
        if model.latent_dim != 2:
            log.warning("models.%s.latent_dim=%d (the thesis' regrasping uses 2)", name, model.latent_dim)
        out[name] = model.fit(td, seed=seed, logger=logger, progress=progress)
    return out


def variants(models: Mapping[str, SynergyModel | None], condition_shift: Mapping[str, float] | None
             ) -> dict[str, tuple[SynergyModel | None, dict[str, float]]]:
    """name -> (model, decode offset). Non-zero entries of ``condition_shift`` add, for every
    conditioned model having those keys, a variant ``<name>@<key><+shift>`` beside the unshifted one."""
    shift = {str(k): float(v) for k, v in dict(condition_shift or {}).items() if float(v) != 0.0}
    out: dict[str, tuple[SynergyModel | None, dict[str, float]]] = {}
    for name, model in models.items():
        out[name] = (model, {})
        if shift and model is not None and model.conditioned and set(shift) <= set(model.condition_keys):
            out[name + "@" + ",".join(f"{k}{v:+g}" for k, v in shift.items())] = (model, shift)
    if shift and len(out) == len(models):
        raise ValueError(f"regrasp.condition_shift={shift}: no conditioned model has all of these condition keys")
    return out


def model_metrics(models: Mapping[str, SynergyModel | None], td: TensorDictBase, grids=(5, 15, 25)) -> dict[str, dict]:
    """Reconstruction error and smoothness (tensorsyn.synergy.evaluation) of every model on ``td``."""
    out = {}
    for name, model in models.items():
        if model is not None:
            start = time.perf_counter()
            out[name] = {**evaluate(model, td, grids), "eval_seconds": time.perf_counter() - start}
    return out
