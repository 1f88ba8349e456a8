"""The chapter-5 thesis page: one protocol, seeds paired with the heuristic, verdicts from intervals."""

import json

from tensorsyn.results_page import render
from tensorsyn.sampling.report import thesis_parts


def _table(average, filtered=None, n=540):
    shape = {"box": average - 5, "cylinder": average - 10, "sphere": average + 15}
    return {"average": average, "n": n, "per_shape": shape, "per_object": {}, "per_grasp_type": {},
            "fit_filter": {"placeable_share": 0.5, "success": {"average": filtered if filtered is not None else average,
                                                               "n": n // 2, "per_shape": shape}}}


def _run(root, sampler, head, seed, average, heuristic, thesis=None, spin="random"):
    d = root / spin / f"{sampler}_{head}_seed{seed}"
    d.mkdir(parents=True)
    m = {"sampler": sampler, "rotation_head": head, "seed": seed, "per_cell": 48, "spin": spin,
         "test_offsets": "data", "data_offsets": {"tripod": {"grasp_size": 0.006, "object_grasp_size": 0.014}},
         "success": _table(average), "heuristic": _table(heuristic, filtered=heuristic + 30),
         "offset_variants": {} if thesis is None else {"thesis": _table(thesis)},
         "rotation_stage": {"kl_per_dim": [0.01, 0.5, 0.0, 0.0], "latent_move_deg": 3.0,
                            "latent_move_per_dim_deg": [1, 2, 0, 0], "kappa": {"median": 2.0}, "sample_spread_deg": 90.0}}
    (d / "metrics.json").write_text(json.dumps(m))


def test_empty_sweep_names_the_command(tmp_path):
    parts = thesis_parts(tmp_path / "missing")
    assert len(parts) == 1 and "chapter5_thesis.sh" in parts[0].notes[0]


def test_verdicts_paired_by_seed_and_departures(tmp_path):
    for seed in range(3):
        h = 25.0 + seed  # the heuristic of each seed moves with the models: pairing by seed removes it
        _run(tmp_path, "model1", "vmf", seed, h + 10 + 0.1 * seed, h, thesis=h + 1)
        _run(tmp_path, "model2", "vmf", seed, h + 5 + 0.2 * seed, h, thesis=h)
        _run(tmp_path, "model3", "vmf", seed, h + (-1, 1, 0)[seed], h, thesis=h - 5 - 0.1 * seed)
        _run(tmp_path, "model3", "nn", seed, h + 20 - 0.3 * seed, h, thesis=h + 10)
        _run(tmp_path, "model3", "vmf", seed, h + 30 + seed, h + 2, spin="palm")
    parts = thesis_parts(tmp_path)
    verdicts = {v.claim: v for p in parts for v in p.verdicts}
    assert verdicts["Table 5.2: Model 1 beats the heuristic"].verdict == "holds"
    assert verdicts["Table 5.2: Model 1 beats the heuristic"].n == 3
    assert verdicts["Table 5.2: Model 3 (vMF) = Variant 1 beats the heuristic"].verdict == "unresolved"
    assert verdicts["Table 5.2: Model 3 > Model 2"].verdict == "reversed"
    assert verdicts["Table 5.2: Model 2 > Model 1"].verdict == "reversed"
    assert verdicts["Table 5.3: vMF head > NN head"].verdict == "reversed"
    assert verdicts["Table 5.2: Model 3 (vMF) = Variant 1 beats the heuristic, thesis' offsets"].verdict == "reversed"
    assert verdicts["Table 5.2: Model 3 (vMF) = Variant 1 beats the heuristic (spin=palm)"].verdict == "holds"
    page = render("chapter 5", "", parts)
    # the heuristic with and without the fit filter, the models on every draw
    assert "| Heuristic | 3 (n 540 draws each) | **26.0 [23.5, 28.5]** | 56.0 [53.5, 58.5] |" in page
    deps = {d.variant: d.effect for p in parts for d in p.departures}
    assert deps["fit filter column (success among placeable draws)"].startswith("heuristic +30.0")
    assert deps["generation.heuristic.spin=palm"].startswith("heuristic +2.0") and "Model 3 (vMF) +31.0" in deps["generation.heuristic.spin=palm"]
    assert deps["sampler.test_offsets=thesis"].startswith("Model 3 (vMF) -5.1")
    assert deps["generation.heuristic.max_draws=1"] == "not measured"
    assert "| tripod | +0.60 | +1.40 |" in page and "0.01 / 0.50 / 0.00 / 0.00" in page
