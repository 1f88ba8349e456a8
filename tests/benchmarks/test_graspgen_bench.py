"""Grasp-evaluation throughput of the chapter-5 data generation, and its agreement with dt = 0.002.

Candidates are the generation's own (prior postures + opposition heuristic with its placement
check) on the 9 objects and 5 sampleable grasp types. The reference runs the same grasps at dt 0.002
without early termination; the benchmarked configuration is conf/generation/chapter5.yaml's
``execution`` (its dt, dropped grasps leave the batch). Both are timed in the same run, in wall time
(evaluations/s on the executor's threads) and in CPU time (evaluations per CPU-second: the number
that does not depend on what else the machine runs); they, their ratio and the agreement go to
``extra_info`` (``--benchmark-json`` keeps them). The issue's targets: >= 50 evaluations/s on 2
cores (>= 25 per CPU-second), >= 95% agreement.
"""

import dataclasses
import time
from pathlib import Path

import numpy as np
import pytest
import torch
from hydra.utils import instantiate
from omegaconf import OmegaConf

from tensorsyn.data import bundled_dataset_path, load_dataset
from tensorsyn.sampling.execution import GraspExecutor
from tensorsyn.sampling.generation import heuristic_candidates, train_prior
from tensorsyn.sampling.heuristic import OppositionHeuristic

CONF = Path(__file__).resolve().parents[2] / "conf"
PER_CELL = 6  # 9 objects x 5 types x 6 = 270 grasps


def _load(group, name):
    return instantiate(OmegaConf.load(CONF / group / f"{name}.yaml"))


@pytest.fixture(scope="module")
def setup():
    torch.set_num_threads(1)
    hand, objects, physics = _load("hand", "shadow"), _load("objects", "thesis"), _load("physics", "grasp")
    gen_cfg = OmegaConf.load(CONF / "generation/chapter5.yaml")
    gen_cfg.per_cell, gen_cfg.shard_size = PER_CELL, PER_CELL
    config = instantiate(gen_cfg)
    prior, types = train_prior(hand, load_dataset(bundled_dataset_path(hand.name), hand)[0], config.grasp_types,
                               config.prior, seed=0)
    heuristic = OppositionHeuristic(hand, config.heuristic, open_fraction=config.execution.open_fraction)
    g = torch.Generator().manual_seed(0)
    objs, posture, position, rotation = [], [], [], []
    with GraspExecutor(hand, physics, config.execution) as placer:
        for obj in objects.dataset_objects():
            for t in types:
                place, *_ = heuristic_candidates(prior, heuristic, t, PER_CELL, g, obj, placer)
                objs += [obj] * PER_CELL
                posture.append(place.posture), position.append(place.position), rotation.append(place.rotation)
    grasps = (objs, torch.cat(posture).numpy(), torch.cat(position).numpy(), torch.cat(rotation).numpy())
    reference_cfg = dataclasses.replace(config.execution, timestep=0.002, early_stop=False)
    with GraspExecutor(hand, physics, reference_cfg) as ref:
        reference, reference_wall, reference_cpu = _timed(ref, objects, grasps)
    return hand, objects, physics, config, grasps, reference, reference_wall, reference_cpu


def _timed(executor, objects, grasps):
    """(result, wall s, CPU s of this process, all threads) of one ``execute`` on compiled scenes."""
    for o in objects.dataset_objects():
        executor.scene_for(o)  # scene compilation is once per object, not per evaluation
    wall, cpu = time.perf_counter(), time.process_time()
    result = executor.execute(*grasps)
    return result, time.perf_counter() - wall, time.process_time() - cpu


def test_graspgen_throughput(benchmark, setup):
    hand, objects, physics, config, grasps, reference, reference_wall, reference_cpu = setup
    with GraspExecutor(hand, physics, config.execution) as executor:
        result, wall, cpu = benchmark.pedantic(_timed, args=(executor, objects, grasps), rounds=1, iterations=1)
    n = len(grasps[0])
    agreement = float(np.mean(result.held == reference.held))
    benchmark.extra_info.update(
        grasps=n, timestep=config.execution.timestep, nthread=config.execution.nthread,
        evals_per_second=n / wall, reference_evals_per_second=n / reference_wall,
        cpu_evals_per_second=n / cpu, reference_cpu_evals_per_second=n / reference_cpu,
        speedup_cpu=reference_cpu / cpu, agreement=agreement, held=int(result.held.sum()),
        reference_held=int(reference.held.sum()), steps=result.steps, reference_steps=reference.steps,
        thesis_evals_per_second=7.5)
    print(benchmark.extra_info)
    assert agreement >= 0.95, f"dt {config.execution.timestep} outcomes agree with dt 0.002 on only {agreement:.1%}"
