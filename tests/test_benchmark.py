"""Benchmarks (tensorsyn/benchmark.py): calls expanded over the axes in order, a finished step skipped
on the next run, a failed one recorded and named while the others go on; the hands report's tables."""

import json
from pathlib import Path

import pytest

from tensorsyn.benchmark import BENCHMARK_RECORD, STEP_RECORD, Benchmark, BenchmarkFailed
from tensorsyn.hands_report import synergy_parts, time_part

STEPS = {"dataset": {"launcher": "datagen", "over": ["hand"], "args": "use_bundled=true hand={hand} progress=false"},
         "synergy": {"launcher": "synergy", "over": ["hand", "seed"], "multirun": True, "args": "hand={hand} seed={seed}"},
         "summary": {"launcher": "report", "args": "sweep_dir={out}/missing report=hands"}}


def test_plan_runs_whole_hands_in_axis_order(tmp_path):
    plan = Benchmark("b", {"hand": ["a", "b"], "seed": [0, 1]}, STEPS).plan(tmp_path)
    assert [(s.name, v) for s, v, _, _ in plan] == [
        ("dataset", {"hand": "a"}), ("synergy", {"hand": "a", "seed": 0}), ("synergy", {"hand": "a", "seed": 1}),
        ("summary", {}),  # not over the hand: once, with the first hand's block
        ("dataset", {"hand": "b"}), ("synergy", {"hand": "b", "seed": 0}), ("synergy", {"hand": "b", "seed": 1})]
    _, _, directory, command = plan[2]
    assert directory == tmp_path / "a" / "synergy" / "s1"
    assert command[1].endswith("launchers/synergy.py") and command[2:4] == ["--multirun", f"hydra.sweep.dir={directory}"]
    assert command[-2:] == ["hand=a", "seed=1"]
    assert plan[3][3][-2:] == [f"sweep_dir={tmp_path}/missing", "report=hands"]


def test_bad_step_configs_are_named():
    with pytest.raises(ValueError, match="step 'x'.*unknown axes \\['seed'\\]"):
        Benchmark("b", {"hand": ["a"]}, {"x": {"launcher": "datagen", "over": ["seed"], "args": ""}}).plan(Path("o"))
    with pytest.raises(ValueError, match="step 'x'.*\\{seed\\}"):
        Benchmark("b", {"hand": ["a"]}, {"x": {"launcher": "datagen", "over": ["hand"], "args": "seed={seed}"}}).plan(Path("o"))
    with pytest.raises(ValueError, match="no launcher"):
        Benchmark("b", {"hand": ["a"]}, {"x": {"launcher": "nope", "over": ["hand"], "args": ""}}).plan(Path("o"))


def test_failed_step_is_named_the_rest_runs_and_a_done_step_is_skipped(tmp_path):
    steps = {"summary": {"launcher": "report", "over": ["hand"], "args": "sweep_dir={out}/missing_{hand} report=hands"},
             "dataset": {"launcher": "datagen", "over": ["hand"], "args": "use_bundled=true hand={hand} progress=false"}}
    bench = Benchmark("b", {"hand": ["shadow"]}, steps)
    with pytest.raises(BenchmarkFailed, match=r"1 step\(s\) failed: summary \{'hand': 'shadow'\} \(rc 1"):
        bench.run(tmp_path)
    failed, done = json.loads((tmp_path / BENCHMARK_RECORD).read_text())["steps"]
    assert failed["rc"] == 1 and not (tmp_path / "shadow" / "summary" / STEP_RECORD).exists()
    assert "no such directory" in (tmp_path / "shadow" / "summary" / "benchmark_step.log").read_text()
    assert done["rc"] == 0 and done["wall_seconds"] > 0 and done["cpu_seconds"] > 0
    assert (tmp_path / "shadow" / "dataset" / "run.json").exists()
    # The next run only retries the failed step: the finished one is not run again.
    (tmp_path / "shadow" / "dataset" / "run.json").unlink()
    with pytest.raises(BenchmarkFailed):
        bench.run(tmp_path)
    assert not (tmp_path / "shadow" / "dataset" / "run.json").exists()


def _synergy_run(path: Path, model: str, seed: int, mse: float, smooth: float) -> None:
    path.mkdir(parents=True)
    metrics = {"model": model, "latent_dim": 2, "seed": seed, "n_metric_joints": 7, "n_posture_entries": 11,
               "reconstruction_mse_deg2": mse, "joint_rmse_deg": mse ** 0.5,
               **{f"smoothness_{s}_n{n}": smooth for s in ("mean", "std") for n in (5, 15, 25)}}
    (path / "metrics.json").write_text(json.dumps(metrics))
    (path / "run.json").write_text(json.dumps({"status": "ok", "seed": seed}))


def test_hands_tables_give_the_interval_over_seeds_per_hand_and_model(tmp_path):
    for seed, (mse, smooth) in enumerate([(10.0, 1.0), (12.0, 2.0), (14.0, 3.0)]):
        _synergy_run(tmp_path / "icub" / "synergy" / f"s{seed}" / "pca_d2", "pca", seed, mse, smooth)
    _synergy_run(tmp_path / "mpl" / "synergy" / "s0" / "pca_d2", "pca", 0, 5.0, 1.0)
    recon, smooth = synergy_parts(tmp_path, ["icub", "mpl", "shadow"])
    table = dict(recon.tables)["Reconstruction, latent dim 2: reconstruction MSE (deg^2: squared joint errors summed "
                               "over the joints, mean over grasps)"]
    assert "| pca | 12.0 [7.0, 17.0] | 5.0 (n=1) |" in table  # t(0.975, 2) * 2 / sqrt(3) = 4.97
    assert "| cvae | - | - |" in table
    assert "`shadow`: no finished synergy run." in recon.notes
    assert "| pca | 2.0 [-0.5, 4.5] | 1.0 (n=1) |" in dict(smooth.tables)[
        "Smoothness N=5, latent dim 2: mean joint-angle change between neighbouring grid points (deg)"]


def test_time_table_sums_each_hands_steps(tmp_path):
    for i, (step, wall) in enumerate([("synergy", 10.0), ("synergy", 20.0), ("force", 5.0)]):
        d = tmp_path / "icub" / f"{step}{i}"
        d.mkdir(parents=True)
        (d / STEP_RECORD).write_text(json.dumps({"step": step, "values": {"hand": "icub"}, "wall_seconds": wall,
                                                 "cpu_seconds": wall / 2}))
    table = time_part(tmp_path, ["icub"]).tables[0][1]
    assert "| hand | force | synergy | total |" in table and "| icub | 5 / 2 | 30 / 15 | 35 / 18 |" in table
