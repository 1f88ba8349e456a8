"""The chapter-3 page's regrasp part from fake run dirs: both anchors, seeds, trajectory-level
comparisons and the smoothness-success verdict (interval over models, their seeds kept together)."""

import json

import numpy as np

from tensorsyn.regrasp.report import REGRASP_COMMAND, save_results, smoothness_success_verdict, thesis_parts

MODELS = {"pca": (40.0, 0.2), "ae": (30.0, 0.4), "vae": (20.0, 0.6), "cvae": (10.0, 0.8)}  # smoothness, success
VARIANTS = [*MODELS, "joint"]


def _fake_run(run_dir, anchor, seed, n_pairs=10, runs=2, lift=0.0):
    """Variant v succeeds on the first share of the pairs (its success rate, +lift for anchor=start),
    the same on every run: per-pair rates 0 or 1."""
    rows = [(v, p, r) for v in range(len(VARIANTS)) for p in range(n_pairs) for r in range(runs)]
    v, p, r = map(np.array, zip(*rows))
    rate = np.array([MODELS[n][1] if n in MODELS else 0.5 for n in VARIANTS]) + lift
    success = p < np.round(rate[v] * n_pairs)
    results = {"variant": v, "pair": p, "run": r, "excluded": np.zeros(len(v), bool), "success": success,
               "contacts_ok": success, "drift": np.full(len(v), 0.01), "rotation": np.full(len(v), 0.1),
               "variants": np.array(VARIANTS), "pairs": np.stack([np.arange(n_pairs), np.arange(n_pairs)[::-1]], 1),
               "settle_held": np.ones(4, bool)}
    metrics = {m: {"smoothness_mean_n15": s + seed, "reconstruction_mse_deg2": 100.0 - s} for m, (s, _) in MODELS.items()}
    run_dir.mkdir(parents=True)
    save_results(run_dir, results, metrics)
    (run_dir / "run.json").write_text(json.dumps({"status": "ok", "seed": seed, "config": {"regrasp": {"anchor": anchor}}}))


def test_regrasp_part_reports_both_anchors_paired_by_trajectory(tmp_path):
    missing = thesis_parts(tmp_path / "none_here")
    assert REGRASP_COMMAND in missing[0].commands and str(tmp_path / "none_here") in missing[0].notes[0]
    for seed in (0, 1, 2):
        _fake_run(tmp_path / f"none_s{seed}", "none", seed)
        _fake_run(tmp_path / f"start_s{seed}", "start", seed, lift=0.1)  # anchoring adds 1 of 10 pairs
    (part,) = thesis_parts(tmp_path)
    text = "\n".join(v.markdown() for v in part.verdicts)
    # smoother -> more success (ties in success across a model's seeds keep rho just above -1)
    assert ("**Figure 3.7: smoother latent space (N=15) -> higher regrasp success (-Spearman rho), anchor=none**: "
            "*holds* (") in text and "n 12 models x seeds (4 x 3; bootstrap over models)" in text
    assert "anchor=start**: *holds*" in text
    assert "**Figure 3.7: cVAE regrasps more often than pca (anchor=none, pp)**: *holds* (60.0 [" in text
    assert "n 10 trajectories (pairs; bootstrap)" in text  # 10 pairs, not 10 x 2 runs x 3 seeds executions
    success, paired = (body for _, body in part.tables)
    assert "| cvae | 80.0 [80.0, 80.0], 3 | 90.0 [90.0, 90.0], 3 | 11.0 | 90 |" in success
    assert "| pca | -30.0 [" in paired and "(n=10)" in paired and "| +10.0 [" in paired
    dep, grasp_set = part.departures
    assert dep.variant == "regrasp.anchor=start" and "cvae +10.0 [" in dep.effect
    assert grasp_set.variant == "grasp_set=thesis_round_robin" and grasp_set.effect == "not measured"


def test_the_correlation_interval_resamples_models_not_seeds():
    points = [(m, s + seed, y + 0.01 * seed) for m, (s, y) in MODELS.items() for seed in range(3)]
    v = smoothness_success_verdict(points, 15)
    assert v.verdict == "holds" and v.n == 12 and "4 x 3" in v.unit
    flat = smoothness_success_verdict([(m, s, 0.5) for m, (s, _) in MODELS.items()], 15)
    assert flat.verdict == "not answerable here"  # success does not vary: no correlation to judge
    two = smoothness_success_verdict(points[:6], 15)
    assert two.verdict == "not answerable here" and "at least 3" in two.reason
