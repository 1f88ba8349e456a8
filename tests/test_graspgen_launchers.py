"""graspgen -> sampler -> report through Hydra at a tiny size: every run dir holds what it should."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TINY = ["generation.objects=[ball_medium,box_small]", "generation.grasp_types=[tip_pinch,tripod]",
        "sizes.default.per_cell=8", "sizes.default.shard_size=4", "generation.prior.epochs=5",
        "generation.execution.close_time=0.3", "generation.execution.shake_time=0.1",
        "generation.execution.hold_time=0.3", "generation.execution.nthread=1", "progress=false"]


def _run(script, *overrides):
    out = subprocess.run([sys.executable, str(ROOT / "launchers" / script), *overrides], cwd=ROOT,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    return out.stdout


def test_graspgen_sampler_and_report(tmp_path):
    """The sampler finds graspgen's data by the shared folder rule (same generation config), says so, and
    does not generate again."""
    roots = f"shards_root={tmp_path / 'generated'}"
    _run("graspgen.py", *TINY, roots, f"hydra.run.dir={tmp_path / 'gen'}", "figure_object=box_small")
    metrics = json.loads((tmp_path / "gen" / "metrics.json").read_text())
    data = Path(metrics["out_dir"])
    assert data.parent == tmp_path / "generated" and data.name.startswith("n8_seed0_")
    assert metrics["grasps"] == 32 and metrics["shards_total"] == 8 and metrics["held"] > 0
    assert 0 <= metrics["generated_data"]["average"] <= 100
    assert (data / "dataset" / "manifest.json").exists() and (tmp_path / "gen" / "run.json").exists()

    run = tmp_path / "sweep" / "model3_vmf"
    stdout = _run("sampler.py", *TINY, roots, "sampler.epochs=3", "eval_per_cell=1", "figure_object=box_small",
                  f"hydra.run.dir={run}")
    assert f"generated data: {data / 'dataset'}" in stdout and "no generated data" not in stdout
    m = json.loads((run / "metrics.json").read_text())
    # One grasp per object and trained grasp type (a type without any held grasp cannot be learnt).
    assert m["sampler"] == "model3" and m["success"]["n"] == 2 * len(m["success"]["per_grasp_type"]) >= 2
    for name in ("sampler.pt", "run.json", "sampled_poses.png"):
        assert (run / name).exists(), name
    stdout = _run("report.py", "report=sampler", f"sweep_dir={tmp_path / 'sweep'}")
    assert "Table 5.2" in stdout and (tmp_path / "sweep" / "sampler_tables.md").exists()
    # one protocol: the heuristic on the same draws (unplaceable draws fail), both offset rules, the rotation stage
    assert m["heuristic"]["n"] == m["success"]["n"] and m["test_offsets"] == "data"
    assert "fit_filter" in m["success"] and "fit_filter" in m["heuristic"]
    assert set(m["offset_variants"]) == {"thesis"} and m["offset_variants"]["thesis"]["n"] == m["success"]["n"]
    assert len(m["rotation_stage"]["kl_per_dim"]) == 4 and "kappa" in m["rotation_stage"]
    # trained=<run dir>: the same sampler evaluated again with other test-time offsets, not retrained
    again = tmp_path / "offsets" / "model3_vmf"
    _run("sampler.py", *TINY, roots, "eval_per_cell=1", "figure_object=box_small", f"trained={run}",
         "sampler.test_offsets=thesis", "also_offsets=[]", f"hydra.run.dir={again}")
    m2 = json.loads((again / "metrics.json").read_text())
    assert m2["trained"] == str(run) and m2["test_offsets"] == "thesis" and m2["offset_variants"] == {}
    assert m2["success"] == m["offset_variants"]["thesis"]  # same sampler, same draws, same rule
    assert m2["heuristic"] == m["heuristic"]                # the cached heuristic of this seed and draw set
