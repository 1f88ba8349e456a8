"""The chapter-5 report: tables from a sweep's metrics.json files, thesis numbers and ordering verdicts."""

import json

import pytest

from tensorsyn.sampling.report import write_report


def _run(root, name, head, average):
    d = root / f"{name}_{head}"
    d.mkdir()
    table = {"average": average, "n": 400, "per_shape": {"box": average - 5, "cylinder": average - 10, "sphere": average + 15},
             "per_object": {"box_small": average - 1}}
    heuristic = {"average": 30.0, "n": 1000, "per_shape": {"box": 25.0, "cylinder": 20.0, "sphere": 45.0},
                 "per_object": {"box_small": 21.0}}
    (d / "metrics.json").write_text(json.dumps({"sampler": name, "rotation_head": head, "success": table, "heuristic": heuristic}))


def test_tables_and_verdicts(tmp_path):
    for name, avg in [("model1", 40.0), ("model2", 45.0), ("model3", 50.0), ("variant2", 49.0), ("variant3", 48.0),
                      ("variant4", 47.0), ("variant5", 46.0), ("variant6", 55.0), ("variant7", 44.0)]:
        _run(tmp_path, name, "vmf", avg)
    _run(tmp_path, "model3", "nn", 52.0)
    out = write_report(tmp_path)
    text = out["tables"].read_text()
    assert "| Model 3 | 45.0 | 40.0 | 65.0 | **50.0** ± 4.9 | 400 | 90.90 |" in text
    assert "Model 3 > Model 2: holds here (+5.0 ± 6.9 pp, not resolved at this sample size)" in text
    assert "Model 1 > Heuristic: holds here (+10.0 ± 5.6 pp, resolved)" in text
    assert "vMF > NN: does NOT hold here (-2.0" in text
    assert "variant 4 best: does NOT hold (best: variant 6)" in text
    assert "variant 7 (no object type) worst: holds" in text
    assert "| box_small | 21.0 | 39.0 |" in text
    assert "| Variant 1 |" in text and out["success_plot"].stat().st_size > 0


def test_empty_sweep_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="no sampler runs"):
        write_report(tmp_path)
