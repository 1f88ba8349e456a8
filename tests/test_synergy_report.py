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
