"""The chapter-5 report: tables from a sweep's metrics.json files, thesis numbers and ordering verdicts."""

import json

import pytest

from tensorsyn.sampling.report import write_report


def _run(root, name, head, average, per_cell=None, heuristic_average=30.0):
    d = root / f"{name}_{head}"
    d.mkdir(parents=True)
    table = {"average": average, "n": 400, "per_shape": {"box": average - 5, "cylinder": average - 10, "sphere": average + 15},
             "per_object": {"box_small": average - 1}, "per_grasp_type": {"tripod": average - 2}}
    heuristic = {"average": heuristic_average, "n": 1000, "per_shape": {"box": 25.0, "cylinder": 20.0, "sphere": 45.0},
                 "per_object": {"box_small": 21.0}, "per_grasp_type": {"tripod": 12.0}}
    extra = {} if per_cell is None else {"per_cell": per_cell}
    (d / "metrics.json").write_text(json.dumps({"sampler": name, "rotation_head": head, "success": table,
                                                "heuristic": heuristic, **extra}))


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
    assert "### Success % per grasp type" in text and "| tripod | 12.0 | 38.0 |" in text
    assert "| Variant 1 |" in text and out["success_plot"].stat().st_size > 0
    assert "size_curve" not in out  # one data size, not recorded (older metrics): no curve


def test_empty_sweep_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="no sampler runs"):
        write_report(tmp_path)


def test_success_against_data_size(tmp_path):
    """Runs at two data sizes in sub-folders of one sweep dir: one table set per size, a size table
    with every model at the sizes it has, and the curve; a model missing at one size is a dash."""
    for name, avg in [("model1", 40.0), ("model3", 50.0)]:
        _run(tmp_path / "n48", name, "vmf", avg, per_cell=48)
    _run(tmp_path / "n500", "model3", "vmf", 70.0, per_cell=500, heuristic_average=55.0)
    m = tmp_path / "n500" / "model3_vmf" / "metrics.json"
    metrics = json.loads(m.read_text())
    metrics["success"].update(covered_share=0.8, covered_sides={"average": 80.0, "n": 320})
    m.write_text(json.dumps(metrics))
    out = write_report(tmp_path)
    text = out["tables"].read_text()
    assert "## Trained on 48 generated grasps per object x grasp type" in text
    assert "## Trained on 500 generated grasps per object x grasp type" in text
    assert "| model | 48 per cell | 500 per cell |" in text
    assert "| model3/vmf | 50.0 ± 4.9 (n 400) | 70.0 ± 4.5 (n 400) |" in text
    assert "| model1/vmf | 40.0 ± 4.8 (n 400) | - |" in text
    assert "| heuristic (the data itself) | 30.0 ± 2.8 (n 1000) | 55.0 ± 3.1 (n 1000) |" in text
    assert out["size_curve"].stat().st_size > 0
    assert "| model3/vmf | 70.0 ± 4.5 | 80.0 ± 4.4 | 80% |" in text  # success on the sides the data covers


def test_trained_sides_are_the_held_grasps_cells(shadow):
    import torch
    from tensordict import TensorDict

    from tensorsyn.data import schema
    from tensorsyn.sampling.evaluation import trained_sides

    types = shadow.grasp_type_names
    train = TensorDict({schema.GRASP_TYPE: schema.one_hot(["tripod", "tip_pinch", "tripod"], types),
                        schema.OBJECT_ID: torch.tensor([0, 1, 0]),
                        schema.SIDE_SIZE: torch.tensor([0.025, 0.04, 0.025])}, batch_size=[3])
    assert trained_sides(train, ["box_medium", "ball_small"], types) == {("box_medium", "tripod", 25),
                                                                        ("ball_small", "tip_pinch", 40)}
