"""The chapter-3 report over seeds: Table 3.1 and Figure 3.5's numbers as mean ± sd over seeds."""

import numpy as np

from tensorsyn.synergy.report import reconstruction_plot, reconstruction_table, smoothness_table


def _rows(seeds):
    rows = []
    for seed in seeds:
        for model, base in (("pca", 100.0), ("vae", 50.0)):
            for dim in (1, 2):
                rows.append({"model": model, "latent_dim": dim, "seed": seed,
                             "reconstruction_mse_deg2": base / dim + seed,
                             **{f"smoothness_mean_n{n}": 10.0 + seed for n in (5, 15, 25)},
                             **{f"smoothness_std_n{n}": 1.0 for n in (5, 15, 25)}})
    return rows


def test_seeds_are_averaged_with_their_spread(tmp_path):
    table = reconstruction_table(_rows([0, 1, 2]))
    sd = np.std([50.0, 51.0, 52.0], ddof=1)
    assert f"| 2 | 51.0 ± {sd:.1f} | **26.0 ± {sd:.1f}** |" in table  # pca 100/2 + seed, vae 50/2 + seed
    smooth = smoothness_table(_rows([0, 1, 2]))
    assert f"| pca | (11.0 ± {sd:.1f}, 1.0) |" in smooth and smooth.splitlines()[0].endswith("seeds |")
    single = reconstruction_table(_rows([0]))
    assert "| 2 | 50.0 | **25.0** |" in single and "±" not in single + smoothness_table(_rows([0]))
    assert reconstruction_plot(_rows([0, 1, 2]), tmp_path / "fig.png").stat().st_size > 0
    partial = [r for r in _rows([0, 1, 2]) if not (r["model"] == "vae" and r["seed"] == 2)]
    assert f"| 2 | 51.0 ± {sd:.1f} | **25.5 ± 0.7 (n=2)** |" in reconstruction_table(partial)


def _write_runs(sweep, rows):
    import json

    for k, r in enumerate(rows):
        run = sweep / r["joints"] / f"{r['model']}_d{r['latent_dim']}_s{r['seed']}_{k}"
        run.mkdir(parents=True)
        (run / "metrics.json").write_text(json.dumps(r))


def test_thesis_parts_judge_table31_over_seeds_and_measure_the_joint_set_departure(tmp_path):
    from tensorsyn.synergy.report import SYNERGY_COMMANDS, thesis_parts

    missing = thesis_parts(tmp_path / "nothing")
    assert len(missing) == 1 and str(tmp_path / "nothing") in missing[0].notes[0] and missing[0].commands == SYNERGY_COMMANDS
    smooth = {"pca": 40.0, "ae": 60.0, "vae": 50.0, "cvae": 20.0}  # cVAE smoothest by far at every seed
    rows = []
    for joints, scale, n_joints in (("independent", 1.0, 18), ("all", 1.3, 24)):
        for seed in (0, 1, 2):
            for model, s in smooth.items():
                for dim in (2, 24):
                    rows.append({"model": model, "latent_dim": dim, "seed": seed, "joints": joints,
                                 "n_metric_joints": n_joints, "n_posture_entries": 24, "reconstruction_mse_deg2": scale * (100.0 / dim + seed),
                                 **{f"smoothness_mean_n{n}": scale * s / n * 5 + 0.1 * seed for n in (5, 15, 25)},
                                 **{f"smoothness_std_n{n}": 1.0 + 0.1 * seed for n in (5, 15, 25)}})
    _write_runs(tmp_path, rows)
    (part,) = thesis_parts(tmp_path)
    text = "\n".join(v.markdown() for v in part.verdicts)
    assert "**Table 3.1: cVAE smoother (lower mean smoothness, N=5, deg) vs pca**: *holds* (20.0 [20.0, 20.0], n 3" in text
    assert "vs vae**: *holds*" in text and "N=25" in text
    # equal smoothness std for every model: PCA's "lowest std" cannot be resolved
    assert "**Table 3.1: PCA lowest smoothness std (N=5, deg; against the runner-up) vs" in text
    assert text.count("PCA lowest smoothness std") == 3 and "std (N=5, deg; against the runner-up) vs ae**: *unresolved*" in text
    assert "vae error stays above 0 at the full latent dim (the KL term; dim 24, deg^2)**: *holds*" in text
    (dep,) = part.departures
    assert dep.variant == "evaluation.joints=all" and "18 on this hand" in dep.default
    assert "cvae 20.1 -> 26.1 deg" in dep.effect and "ordering unchanged" in dep.effect
    headings = [h for h, _ in part.tables]
    assert any("over the 18 independent joints" in h for h in headings)
    assert any("over all 24 posture entries (evaluation.joints=all, the variant)" in h for h in headings)
    alone = tmp_path / "default_only"
    _write_runs(alone, [r for r in rows if r["joints"] == "independent"])
    assert thesis_parts(alone)[0].departures[0].effect == "not measured"
