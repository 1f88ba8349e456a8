"""Regrasp executions per second on 2 rollout threads (settle excluded): the cost that sizes the
experiment (8 variants x 240 trajectories x 5 runs = 9600 executions).

Run with ``.venv/bin/python -m pytest --benchmark-only --benchmark-enable tests/benchmarks``.
"""

import numpy as np
import pytest

from tensorsyn.data import bundled_dataset_path, load_dataset, schema
from tensorsyn.regrasp import RegraspConfig, RegraspExecutor, StartPerturbation, select_grasps
from tensorsyn.regrasp.experiment import schedule, start_posture
from tensorsyn.regrasp.grasps import grasp_type_names
from tensorsyn.regrasp.protocol import targets

BATCH = 40


@pytest.fixture(scope="module")
def setup(shadow, thesis_objects, grasp_physics):
    td, manifest = load_dataset(bundled_dataset_path(shadow.name), shadow)
    g = td[select_grasps(td, manifest, "box_large", "x", 16)][:1]
    with RegraspExecutor(shadow, thesis_objects["box_large"], grasp_physics, RegraspConfig(), nthread=2) as ex:
        pert = StartPerturbation.sample(0, ex.cfg)
        world = ex.world(pert)
        settled = ex.settle([world], [pert], start_posture(g).double().numpy(), g[schema.POSTURE].double().numpy(),
                            g[schema.POSITION].double().numpy(), g[schema.ROTATION].double().numpy(), grasp_type_names(g, shadow.grasp_type_names))
        command = g[schema.POSTURE].double().numpy()[0]
        control = np.stack([schedule(ex, targets(ex.scene, command), np.repeat(command[None], 10, 0), seed)
                            for seed in range(BATCH)])
        yield ex, world, settled, control


def test_regrasp_executions_per_second(benchmark, setup):
    ex, world, settled, control = setup
    rep = lambda a: np.repeat(a, BATCH, 0)  # noqa: E731
    out = benchmark(ex.execute, [world] * BATCH, rep(settled.state), rep(settled.pos), rep(settled.quat), control)
    benchmark.extra_info["executions_per_second"] = BATCH / benchmark.stats.stats.mean
    benchmark.extra_info["steps_per_execution"] = control.shape[1]
    assert len(out) == BATCH
