"""report=tog: Tables 6.1-6.4 and the figures from a sweep's run dirs; the chapter-6 page of report=thesis
(intervals over seeds, verdicts, missing runs named with their command) and conf/benchmark/chapter6.yaml."""

import json
from pathlib import Path

import numpy as np
import pytest

from tensorsyn.rl.report import write_report


def fake_run(d, space, dim, cat, success, seed=0, variants=None, tools=("hammer",), robot="floating", frames=3200,
             entropy=None):
    d.mkdir(parents=True)
    def summary(rate, use=0.25, handoff=0.75):
        return {"success_rate": rate, "success_ci95": [max(0, rate - 0.1), min(1, rate + 0.1)], "mean_return": 30.0,
                "oriented_share": 0.5, "oriented_use": use, "oriented_handoff": handoff,
                "by_category": {"hammer": {"success_rate": rate, "oriented_use": use, "oriented_handoff": handoff}}}

    m = {"measures": "success = lifted; oriented share among successes", "action_space": space, "latent_dim": dim,
         "observe_category": cat, "robot": robot, "tools": list(tools), "seed": seed, "n_envs": 8, "iterations": 10,
         "frames": frames, "best_iteration": 5, "success_rate": success, "oriented_share": 0.5, "mean_return": 30.0,
         "trained": summary(success), "last": summary(success / 2), "random": summary(0.0, float("nan"), float("nan"))}
    if entropy is not None:
        m["entropy_per_dim_min"], m["entropy_per_dim_last"] = entropy
    if variants:
        m["variants"] = {k: summary(v) for k, v in variants.items()}
    (d / "metrics.json").write_text(json.dumps(m))
    rows = ["iteration,frames,seconds,episodes,reward_per_step,return,success_rate,oriented_share,eval_success_rate"]
    rows += [f"{i},{320 * (i + 1)},{i},8,0.5,{20 + i},{0.01 * i},0.5," + ("0.1" if i % 5 == 4 else "") for i in range(10)]
    (d / "curve.csv").write_text("\n".join(rows) + "\n")
    n = 6
    np.savez(d / "eval_outcomes.npz", **{"return": np.ones(n), "success": np.array([1, 1, 0, 1, 1, 0.0]),
                                          "oriented": np.ones(n), "target_distances": np.full((n, 2), 0.05),
                                          "intent": np.array([0, 1, 0, 1, 0, 1]), "category": np.zeros(n, int)})


def test_tables_and_figures(tmp_path):
    fake_run(tmp_path / "0_joint", "joint", None, True, 0.2)
    fake_run(tmp_path / "1_vae", "vae", 2, True, 0.4, variants={"hammer_1": 0.3, "hammer_2": 0.1})
    fake_run(tmp_path / "2_vae", "vae", 2, True, 0.6, seed=1, entropy=(-0.734, -0.5))
    fake_run(tmp_path / "3_vae_d1", "vae", 1, True, 0.1)
    fake_run(tmp_path / "4_vae_nocat", "vae", 2, False, 0.5)
    fake_run(tmp_path / "5_pca_d1", "pca", 1, True, 0.9, variants={"hammer_1": 0.9})
    out = write_report(tmp_path)
    text = out["tables"].read_text()
    assert "| vae | floating, hammer, 3k frames | 2 | 50% ± 10 | 25% ± 5 | 25% ± 0 | 75% ± 0 | 0% ± 0 |" in text
    assert "| joint | floating, hammer, 3k frames | 1 | 20% |" in text
    runs = text.split("### Runs")[1]
    assert "| -0.73, -0.50 |" in runs.split("2_vae")[1].splitlines()[0]  # the training entropy: a collapse shows
    assert runs.split("0_joint")[1].splitlines()[0].endswith("| – |")  # a run from before it was logged
    assert "| pca |" not in text.split("Table 6.2")[0]  # a PCA run at latent dim 1 is not a Table 6.1 row
    assert "Table 6.2" in text and "| 1 | floating, hammer, 3k frames | 1 | 10% |" in text
    assert "| without category | floating, hammer, 3k frames | 1 | 50% |" in text
    # Table 6.4 is the proposed policy's: the PCA run's variants are not pooled in
    assert "| hammer_1 | floating, hammer, 3k frames | 1 | 30% | 25% | 75% |" in text
    assert "| **hammer average** | floating, hammer, 3k frames | | **20%** |" in text
    for key in ("training curves", "training curves, action spaces", "training curves, latent dims",
                "distances to targets (floating, hammer, 3k frames)", "distances to targets, no category (floating, hammer, 3k frames)"):
        assert out[key].stat().st_size > 1000


def test_runs_before_the_thesis_measures_are_left_out(tmp_path):
    fake_run(tmp_path / "0_vae", "vae", 2, True, 0.4)
    (tmp_path / "old").mkdir()
    (tmp_path / "old" / "metrics.json").write_text(json.dumps({"success_rate": 0.9}))  # success then also needed orientation
    text = write_report(tmp_path)["tables"].read_text()
    assert "90%" not in text and "| vae | floating, hammer, 3k frames | 1 | 40% |" in text


def test_robots_tool_sets_and_budgets_are_not_pooled(tmp_path):
    fake_run(tmp_path / "0_vae", "vae", 2, True, 0.4)
    fake_run(tmp_path / "0_vae_long", "vae", 2, True, 0.8, frames=9600)
    fake_run(tmp_path / "0_vae_jaco", "vae", 2, True, 0.2, robot="jaco")
    fake_run(tmp_path / "1_vae3", "vae", 2, True, 0.1, tools=("hammer", "flashlight", "bulb"))
    fake_run(tmp_path / "2_vae3_nocat", "vae", 2, False, 0.3, tools=("hammer", "flashlight", "bulb"))
    text = write_report(tmp_path)["tables"].read_text()
    assert "| vae | jaco, hammer, 3k frames | 1 | 20% |" in text and "| vae | floating, hammer, 10k frames | 1 | 80% |" in text
    assert "| vae | floating, hammer, 3k frames | 1 | 40% |" in text and "| vae | floating, hammer+flashlight+bulb, 3k frames | 1 | 10% |" in text
    table63 = text.split("Table 6.3")[1].split("###")[0]
    assert "| with category | floating, hammer+flashlight+bulb, 3k frames | 1 | 10% |" in table63
    assert "| without category | floating, hammer+flashlight+bulb, 3k frames | 1 | 30% |" in table63


def _page(tmp_path, runs):
    """Fake tog runs below <tmp>/thesis/chapter6 (the benchmark's layout), then the chapter-6 page."""
    from tensorsyn.thesis_report import write_report as write_pages

    root = tmp_path / "thesis" / "chapter6"
    for step, space, dim, cat, seed, success, *variants in runs:
        name = space + ("" if cat else "_nocat") + (f"_d{dim}" if step == "table62" else "")
        fake_run(root / step / f"s{seed}" / name, space, dim, cat, success, seed=seed,
                 tools=("hammer", "flashlight", "bulb"), frames=1_024_000 if step == "table62" else 2_048_000,
                 variants=variants[0] if variants else None)
    page = write_pages(tmp_path / "thesis", hand=None, out_dir=tmp_path / "docs", chapters=["chapter6"])["chapter6"]
    return root, page, page.read_text()


def test_chapter6_page_intervals_verdicts_and_missing_runs(tmp_path):
    success = {"joint": (0.40, 0.42, 0.44), "pca": (0.60, 0.61, 0.65), "vae": (0.80, 0.82, 0.84)}
    runs = [("table61", space, None if space == "joint" else 2, True, seed, rates[seed])
            for seed in range(3) for space, rates in success.items()]
    root, page, text = _page(tmp_path, runs)
    table = text.split("### Table 6.1, floating, hammer+flashlight+bulb, 2048k frames\n")[1].split("###")[0]
    # mean 82.0, sd 2.0 over 3 seeds: t(0.975, 2) * 2 / sqrt(3) = 4.97
    assert "| vae | 3 | 82.0 [77.0, 87.0] | 25.0 [25.0, 25.0] | 75.0 [75.0, 75.0] |" in table
    assert "| 83% |" in table.split("| vae |")[1].splitlines()[0]  # the thesis' number beside ours
    assert "- **Table 6.1 (floating, hammer+flashlight+bulb, 2048k frames): VAE lifts more often than PCA" in text
    assert text.count("*holds* (") == 3  # VAE > PCA, PCA > joint, VAE > joint: each interval above 0
    # fewer seeds than the protocol's: the page names the command that runs the rest
    assert f"Table 6.1: fewer than the protocol's 5 seeds at >= 2M frames for joint (3), pca (3), vae (3); " \
           f"`python launchers/benchmark.py benchmark=chapter6 out_dir={root}` runs what is missing" in text
    assert "Table 6.2: fewer than the protocol's 2 seeds at >= 1M frames for 1 (0), 3 (0), 4 (0), 5 (0);" in text  # dim 2: 3 seeds
    # Figures 6.6 and 6.7 next to the page, linked relative to it
    for name in ("fig6_6_action_spaces", "fig6_7_target_distances"):
        png = page.parent / "chapter6" / f"{name}_floating_hammer-flashlight-bulb_2048k_frames.png"
        assert png.stat().st_size > 1000 and f"](chapter6/{png.name})" in text
    assert "| table61/s0/vae |" in text and "## The thesis' protocol and our departures" in text


def test_chapter6_overlapping_seeds_are_unresolved_and_similarity_is_never_held(tmp_path):
    runs = [("table61", "pca", 2, True, s, r) for s, r in enumerate((0.5, 0.7, 0.6))]
    runs += [("table61", "joint", None, True, s, r) for s, r in enumerate((0.6, 0.5, 0.7))]
    runs += [("table63", "vae", 2, cat, s, r) for s in range(2) for cat, r in ((True, 0.5 + 0.1 * s), (False, 0.5 + 0.1 * s))]
    _, _, text = _page(tmp_path, runs)
    assert "PCA lifts more often than joint (thesis 71% vs 66%)**: *unresolved* (0.0 [" in text
    # a claim of no difference: an interval covering 0 leaves it unresolved, never holds
    assert "success is the same with and without the category (thesis 83% vs 82%; with - without)**: *unresolved*" in text
    assert "No run of the proposed policy (VAE d2, category observed) evaluated the unseen variants" in text


def test_chapter6_without_runs_names_the_benchmark(tmp_path):
    from tensorsyn.thesis_report import write_report as write_pages

    text = write_pages(tmp_path, hand=None, out_dir=tmp_path / "docs", chapters=["chapter6"])["chapter6"].read_text()
    assert f"python launchers/benchmark.py benchmark=chapter6 out_dir={tmp_path / 'chapter6'}" in text
    assert "No finished tog run under" in text


def test_chapter6_benchmark_has_the_protocols_seeds_and_frames():
    """conf/benchmark/chapter6.yaml runs what the page calls the protocol: seeds and frames per table."""
    from omegaconf import OmegaConf

    from tensorsyn.benchmark import Benchmark
    from tensorsyn.rl.report import PROTOCOL_FRAMES, PROTOCOL_SEEDS

    cfg = OmegaConf.load("conf/benchmark/chapter6.yaml")
    plan = Benchmark(cfg.name, cfg.axes, cfg.steps).plan(Path("out"))
    seeds = {}
    for step, values, _, _ in plan:
        seeds.setdefault(step.name, set()).add(values["seed"])
    seeds = {name: len(v) for name, v in seeds.items()}
    actions = {(step.name, values["action"]) for step, values, _, _ in plan if "action" in values}
    assert actions == {("table61", "joint"), ("table61", "pca"), ("table61_vae", "vae")}  # `only` per step
    with pytest.raises(ValueError, match="step 'x': `only` names axes \\['action'\\] that are not in `over`"):
        Benchmark("b", {"seed": [0]}, {"x": {"launcher": "tog", "over": ["seed"], "only": {"action": ["vae"]}, "args": ""}}
                  ).plan(Path("out"))
    assert seeds == {"table61": PROTOCOL_SEEDS["Table 6.1"], "table61_vae": PROTOCOL_SEEDS["Table 6.4"],
                     "table62": PROTOCOL_SEEDS["Table 6.2"], "table63": PROTOCOL_SEEDS["Table 6.3"]}
    frames = {"table61": "Table 6.1", "table61_vae": "Table 6.4", "table62": "Table 6.2", "table63": "Table 6.3"}
    for step in cfg.steps:
        iterations = int(cfg.steps[step].args.split("train.iterations=")[1].split()[0])
        assert iterations * 32 * 40 >= PROTOCOL_FRAMES[frames[step]], step  # conf/tog.yaml: 32 envs x 40 steps
    # seeds outermost: a cut-short benchmark has whole seeds of every table
    order = [v["seed"] for _, v, _, _ in plan]
    assert order == sorted(order)
    # a smoke run: `extra` overrides come after each step's own, so they win
    smoke = Benchmark(cfg.name, cfg.axes, cfg.steps, extra="train.iterations=2 eval.episodes=6").plan(Path("out"))
    assert all(command[-2:] == ["train.iterations=2", "eval.episodes=6"] for _, _, _, command in smoke)
    assert "train.iterations=1600" in smoke[0][3]


def test_chapter6_latent_dims_and_unseen_variants(tmp_path):
    runs = [("table62", "vae", d, True, s, r + 0.01 * s) for s in range(2) for d, r in ((1, 0.2), (2, 0.6), (3, 0.55))]
    runs += [("table61", "vae", 2, True, s, 0.7, {"hammer_1": 0.3 + 0.02 * s, "hammer_2": 0.4, "flashlight_1": 0.6 + 0.01 * s})
             for s in range(2)]
    _, page, text = _page(tmp_path, runs)
    table = text.split("### Table 6.2, floating, hammer+flashlight+bulb, 1024k frames (below the protocol's 1M frames)")
    assert len(table) == 1  # 1.02M frames meets the protocol's 1M
    table = text.split("### Table 6.2, floating, hammer+flashlight+bulb, 1024k frames\n")[1].split("###")[0]
    assert "| 1 | 2 | 20.5 [14.1, 26.9] |" in table and "| 59% |" in table  # t(0.975, 1) * 0.5 / sqrt(2) * sqrt(2) = 6.35
    assert "latent dim 2 lifts more often than dim 1 (thesis 83% vs 59%)**: *holds* (40.0 [40.0, 40.0]" in text
    assert (page.parent / "chapter6" / "fig6_8_latent_dims_floating_hammer-flashlight-bulb_1024k_frames.png").is_file()
    table = text.split("### Table 6.4, floating, hammer+flashlight+bulb, 2048k frames\n")[1].split("###")[0]
    assert "| hammer_1 | 2 | 31.0 [18.3, 43.7] |" in table and "| 43% |" in table
    # per seed the mean of the category's variants (0.35, 0.36), then the interval over seeds
    assert "| **hammer average** | 2 | **35.5 [29.1, 41.9]** | | | **50%** |" in table
    assert "the flashlight variants are lifted more often than the hammer's (thesis 66% vs 50%)**: *holds* (25.0 [25.0, 25.0]" in text
