"""The trajectory variants of the experiment: synergy models trained in-process from their
``conf/model/*.yaml`` configs, the joint-interpolation baseline, and decode-condition shifts."""

from __future__ import annotations

import logging
import time
from pathlib import Path
from typing import Any, Mapping, Sequence

import torch

from hydra.utils import instantiate
from tensordict import TensorDictBase

from tensorsyn.runs import RUN_RECORD, finished_runs, read_json, skipped_note
from tensorsyn.synergy import SynergyModel, load
from tensorsyn.synergy._io import CHECKPOINT_NAME
from tensorsyn.synergy.evaluation import evaluate

log = logging.getLogger(__name__)

JOINT = "joint"  # the joint-space interpolation baseline: no model


def train_models(names: Sequence[str], model_cfgs: Mapping[str, Any], hand, td: TensorDictBase, *, seed: int,
                 logger=None, progress: bool = True, models_from: str | Path | None = None,
                 fingerprint: str | None = None) -> dict[str, SynergyModel | None]:
    """name -> trained model (``None`` for ``joint``), each built with ``instantiate(cfg, hand=hand)``.

    ``models_from`` (a synergy sweep dir): take each model from the run there that trained the same
    constructor config with the same ``seed`` on the dataset with this ``fingerprint`` instead of
    training it again (the regrasp anchors and Table 3.1 then share their models); a model without
    such a run is an error naming it."""
    unknown = [n for n in names if n != JOINT and n not in model_cfgs]
    if unknown:
        raise ValueError(f"regrasp.models: {unknown} have no config under `models` (have {sorted(model_cfgs)} and {JOINT!r})")
    trained = _synergy_runs(Path(models_from), seed, fingerprint) if models_from else None
    out = {}
    for name in names:
        if name == JOINT:
            out[name] = None
            continue
        model = instantiate(model_cfgs[name], hand=hand)
        if model.latent_dim != 2:
            log.warning("models.%s.latent_dim=%d (the thesis' regrasping uses 2)", name, model.latent_dim)
        if trained is None:
            out[name] = model.fit(td, seed=seed, logger=logger, progress=progress)
            continue
        match = [run for run, config in trained if config == model.config]
        if not match:
            raise ValueError(f"regrasp.models_from={models_from}: no finished synergy run trained models.{name} "
                             f"({model.config}) with seed {seed} on dataset {fingerprint}")
        out[name] = load(match[0], hand)
        log.info("models.%s: loaded from %s", name, match[0])
    return out


def _synergy_runs(sweep_dir: Path, seed: int, fingerprint: str | None) -> list[tuple[Path, dict]]:
    """(run dir, model constructor config) of the finished synergy runs below ``sweep_dir`` with this
    training seed and dataset fingerprint."""
    ok, skipped = finished_runs(sweep_dir, CHECKPOINT_NAME)
    skipped_note(skipped, sweep_dir, log)
    out = []
    for run in ok:
        record = read_json(run / RUN_RECORD) if (run / RUN_RECORD).exists() else {}
        if record.get("seed") == seed and record.get("data_manifest", {}).get("fingerprint") == fingerprint:
            out.append((run, torch.load(run / CHECKPOINT_NAME, map_location="cpu", weights_only=True)["config"]))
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


def model_metrics(models: Mapping[str, SynergyModel | None], td: TensorDictBase, hand, grids=(5, 15, 25),
                  joints: str = "independent") -> dict[str, dict]:
    """Reconstruction error and smoothness (tensorsyn.synergy.evaluation, over ``hand``'s joint set
    ``joints``) of every model on ``td``."""
    out = {}
    for name, model in models.items():
        if model is not None:
            start = time.perf_counter()
            out[name] = {**evaluate(model, td, hand, grids, joints), "eval_seconds": time.perf_counter() - start}
    return out
