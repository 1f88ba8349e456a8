"""report=tog: Tables 6.1-6.4 and the figures from a sweep's run dirs."""

import json

import numpy as np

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
