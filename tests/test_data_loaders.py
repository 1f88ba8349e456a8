"""Loading a user's grasp files: every malformed input fails naming file, row and column."""

import csv
import math
import warnings

import hydra
import numpy as np
import omegaconf
import pytest
import torch
from tensordict import TensorDict

from tensorsyn.data.loaders import DatasetError, load_grasps, write_grasps_csv
from tensorsyn.data.schema import OBJECT_SHAPES
from tensorsyn.hands import HandKinematics
from tensorsyn.hands.mjcf import joint_limits


GRASP_TYPES = list(omegaconf.OmegaConf.load("conf/hand/shadow.yaml").grasp_types)  # the Shadow hand's vocabulary


@pytest.fixture(scope="module")
def hand():
    return hydra.utils.instantiate(omegaconf.OmegaConf.load("conf/hand/shadow.yaml"))


@pytest.fixture(scope="module")
def limits(hand):
    return joint_limits(hand)


@pytest.fixture
def grasps(hand, limits):
    """Six grasps within the joint limits whose coupled joints follow their drivers, as a real hand's do."""
    n = 6
    g = torch.Generator().manual_seed(0)
    return TensorDict({
        "posture": hand.apply_coupling(limits[:, 0] + torch.rand(n, len(limits), generator=g) * (limits[:, 1] - limits[:, 0])),
        "grasp_type": torch.eye(len(GRASP_TYPES))[torch.arange(n)],
        "object_shape": torch.eye(len(OBJECT_SHAPES))[torch.arange(n) % 3],
        "object_size": torch.tensor([0.0, 0.5, 1.0, 0.25, 0.5, 0.0]),
        "side_size": torch.rand(n, generator=g) * 0.05,
        "grasp_size": torch.rand(n, generator=g) * 0.1,
    }, batch_size=[n])


def read_rows(path):
    with open(path, newline="") as f:
        header, *rows = csv.reader(f)
    return header, rows


def write_rows(path, header, rows):
    with open(path, "w", newline="") as f:
        csv.writer(f).writerows([header, *rows])
    return path


@pytest.fixture
def table(tmp_path, hand, grasps):
    """A valid CSV's header and rows, to edit; ``table.save()`` writes them to ``bad.csv``."""
    header, rows = read_rows(write_grasps_csv(grasps, tmp_path / "good.csv", hand))

    class Table:
        def save(self):
            return write_rows(tmp_path / "bad.csv", self.header, self.rows)

        def set(self, row, column, value):
            self.rows[row - 1][self.header.index(column)] = value
            return self.save()

    t = Table()
    t.header, t.rows = header, rows
    return t


def expect_error(path, hand, *fragments, **kwargs):
    with pytest.raises(DatasetError) as e:
        load_grasps(path, hand, **kwargs)
    for fragment in (str(path), *fragments):
        assert fragment in str(e.value), (fragment, str(e.value))
    return str(e.value)


@pytest.mark.parametrize("angle_unit", ["rad", "deg"])
def test_csv_round_trip_is_exact(tmp_path, hand, grasps, angle_unit):
    path = write_grasps_csv(grasps, tmp_path / "g.csv", hand, angle_unit)
    loaded = load_grasps(path, hand, angle_unit=angle_unit)
    assert set(loaded.keys()) == set(grasps.keys())
    for key in grasps.keys():
        assert loaded[key].dtype == grasps[key].dtype and torch.equal(loaded[key], grasps[key]), key


def test_exporter_writes_only_the_documented_columns(tmp_path, hand, grasps):
    stored = grasps.clone()
    stored["object_id"] = torch.zeros(6, dtype=torch.long)
    stored["measured_posture"] = stored["posture"]
    header, rows = read_rows(write_grasps_csv(stored, tmp_path / "g.csv", hand))
    assert header == [*hand.joints, "grasp_type", "object_shape", "object_size", "side_size", "grasp_size"]
    assert rows[0][24:27] == ["tripod", "sphere", "0.0"] and len(rows) == 6
    assert [p.name for p in tmp_path.iterdir()] == ["g.csv"]


def test_degrees_are_converted_to_radians(tmp_path, hand, grasps):
    deg = load_grasps(write_grasps_csv(grasps, tmp_path / "d.csv", hand, "deg"), hand, angle_unit="deg")
    header, rows = read_rows(tmp_path / "d.csv")
    assert float(rows[0][header.index("robot0:FFJ2")]) == pytest.approx(math.degrees(grasps["posture"][0, 3].item()))
    assert torch.equal(deg["posture"], grasps["posture"])
    with pytest.raises(ValueError, match="angle_unit"):
        load_grasps(tmp_path / "d.csv", hand, angle_unit="grad")


def test_grasp_size_from_forward_kinematics_when_absent(tmp_path, hand, grasps):
    loaded = load_grasps(write_grasps_csv(grasps.exclude("grasp_size"), tmp_path / "g.csv", hand), hand)
    expected = HandKinematics(hand).grasp_size(grasps["posture"].double()).float()
    assert torch.equal(loaded["grasp_size"], expected)
    assert ((expected > 0.005) & (expected < 0.3)).all()
    assert "side_size" in loaded.keys()


def test_prefixless_joint_names_accepted(table, hand, grasps):
    table.header = [h.split(":", 1)[-1] for h in table.header]
    assert "FFJ3" in table.header
    assert torch.equal(load_grasps(table.save(), hand)["posture"], grasps["posture"])


def test_joint_given_twice_rejected(table, hand):
    table.header[table.header.index("robot0:FFJ3")] = "FFJ3"
    table.header.append("robot0:FFJ3")
    table.rows = [r + ["0"] for r in table.rows]
    expect_error(table.save(), hand, "'robot0:FFJ3' given twice", "'FFJ3'")


def test_missing_joint_columns_listed(table, hand):
    for name in ("robot0:MFJ2", "robot0:THJ0"):
        j = table.header.index(name)
        del table.header[j]
        for r in table.rows:
            del r[j]
    expect_error(table.save(), hand, "missing columns ['robot0:MFJ2', 'robot0:THJ0']")


def test_missing_label_column_listed(table, hand):
    j = table.header.index("object_shape")
    del table.header[j]
    for r in table.rows:
        del r[j]
    expect_error(table.save(), hand, "missing columns ['object_shape']")


def test_unknown_columns_listed(table, hand):
    table.header += ["FFJ9", "force"]
    table.rows = [r + ["0", "1"] for r in table.rows]
    expect_error(table.save(), hand, "unknown columns ['FFJ9', 'force']", "FFJ3", "grasp_type")


@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
def test_non_finite_angle_names_row_and_column(table, hand, value):
    expect_error(table.set(3, "robot0:FFJ2", value), hand, "row 3 (line 4)", "column 'robot0:FFJ2'", "not a finite")


@pytest.mark.parametrize("value", ["abc", "", "1,5"])
def test_non_numeric_cell_names_row_and_column(table, hand, value):
    msg = expect_error(table.set(2, "robot0:THJ1", value), hand, "row 2 (line 3)", "column 'robot0:THJ1'")
    assert f"{value!r} is not a number" in msg


def test_out_of_limit_angle_names_value_and_limit(table, hand):
    expect_error(table.set(5, "robot0:FFJ2", "2.0"), hand, "row 5 (line 6)", "column 'robot0:FFJ2'",
                 "2 rad is outside the joint limits [0, 1.571] rad", "clip=True")


def test_out_of_limit_in_degrees_reported_in_degrees(tmp_path, hand, grasps):
    header, rows = read_rows(write_grasps_csv(grasps, tmp_path / "d.csv", hand, "deg"))
    rows[0][header.index("robot0:THJ4")] = "-75"
    path = write_rows(tmp_path / "bad.csv", header, rows)
    expect_error(path, hand, "row 1 (line 2)", "column 'robot0:THJ4'", "-75 deg is outside the joint limits [-59.98",
                 angle_unit="deg")


def test_limit_tolerance_accepts_rounding_and_clamps(table, hand, limits):
    upper = limits[3, 1].item()  # robot0:FFJ2
    path = table.set(1, "robot0:FFJ2", repr(upper + 5e-7))
    assert load_grasps(path, hand)["posture"][0, 3].item() == upper
    expect_error(table.set(1, "robot0:FFJ2", repr(upper + 1e-5)), hand, "row 1 (line 2)", "column 'robot0:FFJ2'")


def test_clip_true_clips_only_the_offending_angles(table, hand, grasps, limits):
    table.set(2, "robot0:FFJ2", "3.0")
    path = table.set(4, "robot0:THJ4", "-2.5")
    with pytest.warns(UserWarning, match="clipped 2 joint angles in 2 grasps"):
        posture = load_grasps(path, hand, clip=True)["posture"]
    assert posture[1, 3] == limits[3, 1] and posture[3, 19] == limits[19, 0]
    expected = grasps["posture"].clone()
    expected[1, 3], expected[3, 19] = limits[3, 1], limits[19, 0]
    assert torch.equal(posture, expected)


@pytest.mark.parametrize("column, value", [("grasp_type", "pinch"), ("object_shape", "cone")])
def test_unknown_label_lists_valid_ones(table, hand, column, value):
    vocab = GRASP_TYPES if column == "grasp_type" else OBJECT_SHAPES
    expect_error(table.set(4, column, value), hand, "row 4 (line 5)", f"column '{column}'",
                 f"unknown label '{value}'", ", ".join(vocab))


def test_object_size_accepts_labels_and_numbers(table, hand):
    for row, value in enumerate(["small", "medium", "large", "0.25", " large ", "1"], start=1):
        table.set(row, "object_size", value)
    sizes = load_grasps(table.save(), hand)["object_size"]
    assert sizes.tolist() == [0.0, 0.5, 1.0, 0.25, 1.0, 1.0]


@pytest.mark.parametrize("value, problem", [("1.5", "1.5 is outside [0, 1]"),
                                            ("huge", "'huge' is not a number or one of small, medium, large")])
def test_bad_object_size(table, hand, value, problem):
    expect_error(table.set(6, "object_size", value), hand, "row 6 (line 7)", "column 'object_size'", problem)


@pytest.mark.parametrize("column, value", [("side_size", "-0.01"), ("grasp_size", "5.2")])
def test_sizes_must_be_metres(table, hand, column, value):
    expect_error(table.set(1, column, value), hand, "row 1 (line 2)", f"column '{column}'", "sizes are in metres")


def test_ragged_row_named(table, hand):
    table.rows[2] = table.rows[2][:-1]
    expect_error(table.save(), hand, "row 3 (line 4)", "cells but the header has")


def test_blank_lines_skipped_and_line_numbers_kept(tmp_path, table, hand, grasps):
    table.set(3, "robot0:FFJ2", "x")
    lines = (tmp_path / "bad.csv").read_text().splitlines()
    (tmp_path / "bad.csv").write_text("\n".join(lines[:2] + [""] + lines[2:] + ["", ""]) + "\n")
    expect_error(tmp_path / "bad.csv", hand, "row 3 (line 5)")
    table.set(3, "robot0:FFJ2", repr(grasps["posture"][2, 3].item()))
    lines = (tmp_path / "bad.csv").read_text().splitlines()
    (tmp_path / "bad.csv").write_text("\ufeff" + "\n".join(lines + [""]) + "\n")  # Excel's BOM too
    assert torch.equal(load_grasps(tmp_path / "bad.csv", hand)["posture"], grasps["posture"])


def test_empty_files(tmp_path, table, hand):
    (tmp_path / "zero.csv").write_bytes(b"")
    expect_error(tmp_path / "zero.csv", hand, "empty file")
    (tmp_path / "zero.npz").write_bytes(b"")
    expect_error(tmp_path / "zero.npz", hand, "empty file")
    table.rows = []
    expect_error(table.save(), hand, "no grasps")


def test_unsupported_suffix_and_encoding(tmp_path, table, hand):
    (tmp_path / "g.txt").write_text("x")
    expect_error(tmp_path / "g.txt", hand, "unsupported file type '.txt'")
    (tmp_path / "latin1.csv").write_bytes(table.save().read_bytes() + "caf\xe9".encode("latin-1"))
    expect_error(tmp_path / "latin1.csv", hand, "cannot read as UTF-8 CSV")


def npz_labels(grasps):
    return {"grasp_type": np.array([GRASP_TYPES[i] for i in grasps["grasp_type"].argmax(-1)]),
            "object_shape": np.array([OBJECT_SHAPES[i] for i in grasps["object_shape"].argmax(-1)]),
            "object_size": grasps["object_size"].numpy(), "side_size": grasps["side_size"].numpy()}


def test_npz_posture_layout(tmp_path, hand, grasps):
    labels, names = npz_labels(grasps), hand.joints
    np.savez(tmp_path / "g.npz", posture=grasps["posture"].numpy(), joint_names=np.array(names), **labels)
    loaded = load_grasps(tmp_path / "g.npz", hand)
    for key in ("posture", "grasp_type", "object_shape", "object_size", "side_size"):
        assert torch.equal(loaded[key], grasps[key]), key
    assert torch.equal(loaded["grasp_size"], HandKinematics(hand).grasp_size(grasps["posture"].double()).float())


def test_npz_per_joint_layout_in_degrees_with_short_names(tmp_path, hand, grasps):
    posture = grasps["posture"].double().numpy()
    per_joint = {j.split(":")[-1]: np.degrees(posture[:, i]) for i, j in enumerate(hand.joints)}
    np.savez(tmp_path / "g.npz", **per_joint, **npz_labels(grasps))
    assert torch.equal(load_grasps(tmp_path / "g.npz", hand, angle_unit="deg")["posture"], grasps["posture"])


def test_npz_errors_name_index_and_column(tmp_path, hand, grasps):
    labels, names = npz_labels(grasps), hand.joints
    posture = grasps["posture"].numpy().copy()
    posture[4, 3] = np.nan
    np.savez(tmp_path / "nan.npz", posture=posture, joint_names=np.array(names), **labels)
    expect_error(tmp_path / "nan.npz", hand, "index 4", "column 'robot0:FFJ2'", "not a finite")
    np.savez(tmp_path / "nonames.npz", posture=posture, **labels)
    expect_error(tmp_path / "nonames.npz", hand, "needs an array 'joint_names'")
    np.savez(tmp_path / "short.npz", posture=grasps["posture"].numpy(), joint_names=np.array(names),
             **{**labels, "object_size": labels["object_size"][:-1]})
    expect_error(tmp_path / "short.npz", hand, "column 'object_size'", "shape [5]; expected [6]")
    np.savez(tmp_path / "label.npz", posture=grasps["posture"].numpy(), joint_names=np.array(names),
             **{**labels, "grasp_type": np.array(["tripod"] * 5 + ["fist"])})
    expect_error(tmp_path / "label.npz", hand, "index 5", "column 'grasp_type'", "unknown label 'fist'")
    np.savez(tmp_path / "empty.npz", posture=np.zeros((0, 24)), joint_names=np.array(names),
             **{k: v[:0] for k, v in labels.items()})
    expect_error(tmp_path / "empty.npz", hand, "no grasps")
    np.savez(tmp_path / "pickled.npz", posture=grasps["posture"].numpy(), joint_names=np.array(names),
             **{**labels, "grasp_type": np.array(list(labels["grasp_type"]), dtype=object)})
    expect_error(tmp_path / "pickled.npz", hand, "cannot read as NPZ")


def test_all_defects_of_a_file_in_one_error(table, hand):
    table.set(1, "robot0:THJ1", "abc")
    table.set(2, "robot0:FFJ2", "2.0")
    table.set(3, "grasp_type", "pinch_of_salt")
    path = table.set(4, "side_size", "3")
    msg = expect_error(path, hand, "4 problems:", "row 1 (line 2), column 'robot0:THJ1': 'abc' is not a number",
                       "row 2 (line 3), column 'robot0:FFJ2': 2 rad is outside the joint limits",
                       "row 3 (line 4), column 'grasp_type': unknown label 'pinch_of_salt'",
                       "row 4 (line 5), column 'side_size': 3 is outside [0, 1) m")
    assert len(msg.splitlines()) == 5


def test_many_defects_are_capped_and_counted(table, hand):
    from tensorsyn.data.loaders import MAX_PROBLEMS

    for r in table.rows:
        r[table.header.index("robot0:FFJ2")] = "x"
        r[table.header.index("robot0:MFJ2")] = "y"
        r[table.header.index("robot0:RFJ2")] = "z"
        r[table.header.index("robot0:LFJ2")] = "w"
    msg = expect_error(table.save(), hand, f"24 problems (the first {MAX_PROBLEMS}):")
    assert len(msg.splitlines()) == 1 + MAX_PROBLEMS


def test_degrees_flag_on_a_radians_file_warns(tmp_path, hand, grasps):
    path = write_grasps_csv(grasps, tmp_path / "rad.csv", hand)  # radians
    with pytest.warns(UserWarning, match="looks like radians; pass angle_unit=rad"):
        load_grasps(path, hand, angle_unit="deg")


def test_radians_flag_on_a_degrees_file_says_so(tmp_path, hand, grasps):
    path = write_grasps_csv(grasps, tmp_path / "deg.csv", hand, "deg")
    expect_error(path, hand, "the file looks like degrees; pass angle_unit=deg")


def test_clip_refuses_a_degrees_file_and_says_how_to_convert(tmp_path, hand, grasps):
    """data.clip=true on a degrees file would clip nearly every angle to a limit: refused, not warned."""
    path = write_grasps_csv(grasps, tmp_path / "deg.csv", hand, "deg")
    message = expect_error(path, hand, "more than a full turn: the file looks like degrees; pass angle_unit=deg",
                           "radians = degrees * pi / 180", "clip=True would only clip them", clip=True)
    assert message.count("\n") == 0  # that one problem, not a line per clipped angle
    good = write_grasps_csv(grasps, tmp_path / "rad.csv", hand)
    torch.testing.assert_close(load_grasps(good, hand, clip=True)["posture"], grasps["posture"])
    torch.testing.assert_close(load_grasps(path, hand, angle_unit="deg", clip=True)["posture"], grasps["posture"])


def test_swapped_coupled_joint_headers_warn(table, hand):
    """Swapped headers are invisible in the values except where a coupled joint stops following its driver."""
    for row in table.rows:
        row[table.header.index("robot0:FFJ1")], row[table.header.index("robot0:FFJ0")] = "0.8", repr(1.1418 * 0.8)
    table.save()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_grasps(table.save(), hand)  # coupled as the hand config says: no warning
    i, k = table.header.index("robot0:FFJ1"), table.header.index("robot0:FFJ0")
    table.header[i], table.header[k] = "robot0:FFJ0", "robot0:FFJ1"
    with pytest.warns(UserWarning, match=r"column 'robot0:FFJ0' does not follow 'robot0:FFJ1' \(robot0:FFJ0 = 1.1418 x "
                                         r"robot0:FFJ1 in hand 'shadow'\) in 6 of 6 grasps .*check the column names"):
        load_grasps(table.save(), hand)


def test_coupled_joint_stays_within_its_mjcf_limit(hand, limits):
    """J0 = 1.1418 x J1: a fully bent middle joint must not drive the distal one past its range."""
    posture = limits[:, 1].clone()[None].double()
    coupled = hand.apply_coupling(posture)
    for name, c in dict(hand.coupled).items():
        j, d = hand.joint_index(name), hand.joint_index(c["driver"])
        assert c["ratio"] * limits[d, 1] > limits[j, 1] + 0.1  # the unclamped value would be outside
        assert coupled[0, j] == pytest.approx(float(limits[j, 1]))
    half = hand.apply_coupling(posture * 0.5)
    for name, c in dict(hand.coupled).items():
        j, d = hand.joint_index(name), hand.joint_index(c["driver"])
        assert half[0, j] == pytest.approx(c["ratio"] * float(half[0, d]))  # inside: the plain ratio


def _bundled(hand):
    from tensorsyn.data import bundled_dataset_path, load_dataset

    return load_dataset(bundled_dataset_path(hand.name), hand)[0]


def test_bundled_dataset_round_trips_through_csv(tmp_path, hand):
    """Any dataset the synthesizer makes can be exported with write_grasps_csv and read back equal."""
    td = _bundled(hand)
    back = load_grasps(write_grasps_csv(td, tmp_path / "bundled.csv", hand), hand)
    for key in back.keys():
        assert torch.equal(back[key], td[key]), key
    assert set(back.keys()) >= {"posture", "grasp_type", "object_shape", "object_size", "side_size", "grasp_size"}
