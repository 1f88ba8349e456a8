"""Dataset store: round trip, atomic writes, fingerprints, schema and hand checks, summary."""

import json
import os
import re
import shutil

import hydra
import numpy as np
import omegaconf
import pytest
import torch
from tensordict import TensorDict

from tensorsyn.data import store
from tensorsyn.data.schema import OBJECT_SHAPES, SCHEMA_VERSION
from tensorsyn.data.store import (DatasetError, bundled_dataset_path, dataset_fingerprint, load_dataset,
                                  save_dataset, summarize)

N_JOINTS = 24
GRASP_TYPES = list(omegaconf.OmegaConf.load("conf/hand/shadow.yaml").grasp_types)  # the Shadow hand's vocabulary


@pytest.fixture(scope="module")
def hand():
    return hydra.utils.instantiate(omegaconf.OmegaConf.load("conf/hand/shadow.yaml"))


def make_dataset(n=12, seed=0):
    """Every schema key, random but valid."""
    g = torch.Generator().manual_seed(seed)
    rotation = torch.randn(n, 4, generator=g)
    return TensorDict({
        "posture": torch.rand(n, N_JOINTS, generator=g),
        "measured_posture": torch.rand(n, N_JOINTS, generator=g),
        "grasp_type": torch.eye(len(GRASP_TYPES))[torch.arange(n) % len(GRASP_TYPES)],
        "object_shape": torch.eye(len(OBJECT_SHAPES))[torch.arange(n) % len(OBJECT_SHAPES)],
        "object_size": torch.tensor([0.0, 0.5, 1.0])[torch.arange(n) // 2 % 3],
        "side_size": torch.rand(n, generator=g) * 0.05,
        "grasp_size": torch.rand(n, generator=g) * 0.1,
        "object_grasp_size": torch.rand(n, generator=g) * 0.1,
        "position": torch.randn(n, 3, generator=g) * 0.05,
        "rotation": rotation / rotation.norm(dim=-1, keepdim=True),
        "object_id": torch.arange(n) % 2,
        "side_id": torch.zeros(n, dtype=torch.long),
        "verified": torch.arange(n) % 3 != 0,
    }, batch_size=[n])


def manifest_for(hand, **extra):
    return {"hand": hand.name, "joints": hand.joints, "grasp_types": GRASP_TYPES, "seed": 7, "generator_version": "synth-test",
            "objects": ["ball", "cube"], **extra}


def test_round_trip_equal_in_memory_and_manifest_complete(tmp_path, hand):
    td = make_dataset()
    save_dataset(td, tmp_path / "ds", manifest_for(hand, note="kept", counts={"grasps": -1}))
    loaded, manifest = load_dataset(tmp_path / "ds", hand)
    assert set(loaded.keys()) == set(td.keys())
    for key in td.keys():
        assert loaded[key].dtype == td[key].dtype and torch.equal(loaded[key], td[key]), key
    assert manifest["hand"] == "shadow" and manifest["joints"] == hand.joints
    assert (manifest["seed"], manifest["generator_version"], manifest["objects"]) == (7, "synth-test", ["ball", "cube"])
    assert manifest["schema_version"] == SCHEMA_VERSION and manifest["note"] == "kept"
    assert manifest["grasp_types"] == list(GRASP_TYPES) and manifest["object_shapes"] == list(OBJECT_SHAPES)
    assert manifest["units"]["posture"] == "rad" and manifest["units"]["grasp_size"] == "m"
    assert manifest["counts"]["grasps"] == 12 and manifest["counts"]["verified"] == 8  # computed, not the caller's
    assert manifest["counts"]["grasp_type"]["tripod"] == 2 and manifest["counts"]["object_shape"]["box"] == 4
    assert manifest["fingerprint"] == dataset_fingerprint(td)
    # In memory: no file behind the tensors, so deleting the dataset does not touch them.
    assert all(type(v) is torch.Tensor for v in loaded.values()), {k: type(v) for k, v in loaded.items()}
    shutil.rmtree(tmp_path / "ds")
    assert torch.equal(loaded["posture"], td["posture"])


def test_optional_manifest_fields_default_and_required_ones_enforced(tmp_path, hand):
    td = make_dataset().exclude("object_id")
    required = {"hand": "shadow", "joints": hand.joints, "grasp_types": GRASP_TYPES}
    save_dataset(td, tmp_path / "ds", required)
    manifest = json.loads((tmp_path / "ds" / "manifest.json").read_text())
    assert (manifest["seed"], manifest["generator_version"], manifest["objects"]) == (None, None, [])
    with pytest.raises(ValueError, match=r"lacks \['joints', 'grasp_types'\]"):
        save_dataset(td, tmp_path / "other", {"hand": "shadow"})
    with pytest.raises(DatasetError, match="non-empty list of distinct names"):
        save_dataset(td, tmp_path / "other", {**required, "grasp_types": ["tripod", "tripod"]})
    with pytest.raises(DatasetError, match="field 'object_id': present but the manifest lists no objects"):
        save_dataset(make_dataset(), tmp_path / "other", required)
    assert not (tmp_path / "other").exists()


def test_overwrite_replaces_dataset_and_leaves_no_temp_dirs(tmp_path, hand):
    save_dataset(make_dataset(seed=0), tmp_path / "ds", manifest_for(hand))
    new = make_dataset(n=5, seed=1)
    save_dataset(new, tmp_path / "ds", manifest_for(hand))
    loaded, manifest = load_dataset(tmp_path / "ds")
    assert manifest["fingerprint"] == dataset_fingerprint(new) and torch.equal(loaded["posture"], new["posture"])
    assert os.listdir(tmp_path) == ["ds"]


def test_replacing_a_dataset_is_one_atomic_exchange(tmp_path, hand, monkeypatch):
    """On Linux the new dataset and the old one swap in one renameat2: no moment without a dataset."""
    save_dataset(make_dataset(seed=0), tmp_path / "ds", manifest_for(hand))

    def no_replace(src, dst):
        raise AssertionError(f"os.replace({src}, {dst}): the dataset was not exchanged atomically")
    monkeypatch.setattr(store.os, "replace", no_replace)
    new = make_dataset(n=5, seed=1)
    save_dataset(new, tmp_path / "ds", manifest_for(hand))
    monkeypatch.undo()
    assert load_dataset(tmp_path / "ds")[1]["fingerprint"] == dataset_fingerprint(new)
    assert os.listdir(tmp_path) == ["ds"]


def _fail_manifest_write(monkeypatch):
    def boom(*args, **kwargs):
        raise OSError("disk full")
    monkeypatch.setattr(store.json, "dump", boom)  # the tensors are written by then


def _fail_final_rename(monkeypatch):
    real = os.replace

    def replace(src, dst):
        if ".tmp-" in str(src):
            raise OSError("rename failed")
        return real(src, dst)
    monkeypatch.setattr(store.os, "replace", replace)
    monkeypatch.setattr(store, "_exchange", lambda a, b: False)  # the fallback without renameat2


@pytest.mark.parametrize("break_write", [_fail_manifest_write, _fail_final_rename])
def test_failed_write_keeps_previous_dataset_and_no_partial_files(tmp_path, hand, monkeypatch, break_write):
    old = make_dataset(seed=0)
    save_dataset(old, tmp_path / "ds", manifest_for(hand))
    break_write(monkeypatch)
    with pytest.raises(OSError):
        save_dataset(make_dataset(seed=1), tmp_path / "ds", manifest_for(hand))
    with pytest.raises(OSError):
        save_dataset(make_dataset(seed=1), tmp_path / "fresh", manifest_for(hand))
    monkeypatch.undo()
    assert os.listdir(tmp_path) == ["ds"]
    loaded, manifest = load_dataset(tmp_path / "ds")
    assert manifest["fingerprint"] == dataset_fingerprint(old) and torch.equal(loaded["posture"], old["posture"])


def test_unserializable_manifest_writes_nothing(tmp_path, hand):
    with pytest.raises(TypeError):
        save_dataset(make_dataset(), tmp_path / "ds", manifest_for(hand, config=object()))
    assert os.listdir(tmp_path) == []


def test_fingerprint_tracks_every_bit_but_not_key_order():
    td = make_dataset()
    assert dataset_fingerprint(td) == dataset_fingerprint(td.clone())
    reordered = TensorDict({k: td[k] for k in reversed(list(td.keys()))}, batch_size=td.batch_size)
    assert dataset_fingerprint(reordered) == dataset_fingerprint(td)
    nudged = td.clone()
    nudged["posture"][3, 5] = float(np.nextafter(np.float32(nudged["posture"][3, 5].item()), np.float32(2.0)))
    assert dataset_fingerprint(nudged) != dataset_fingerprint(td)
    renamed = td.clone()
    renamed["extra"] = renamed["side_size"]
    assert dataset_fingerprint(renamed) != dataset_fingerprint(td)
    retyped = td.clone()
    retyped["side_id"] = retyped["side_id"].int()
    assert dataset_fingerprint(retyped) != dataset_fingerprint(td)


def test_joint_order_mismatch_names_both_orders(tmp_path, hand):
    reversed_joints = list(reversed(hand.joints))
    save_dataset(make_dataset(), tmp_path / "ds", manifest_for(hand, joints=reversed_joints))
    with pytest.raises(DatasetError) as e:
        load_dataset(tmp_path / "ds", hand)
    msg = str(e.value)
    assert str(tmp_path / "ds" / "manifest.json") in msg
    assert str(reversed_joints) in msg and str(hand.joints) in msg
    load_dataset(tmp_path / "ds")  # without a hand the order is the dataset's own business


def test_load_with_hand_reencodes_a_subset_vocabulary_and_rejects_unknown_types(tmp_path, hand):
    """A dataset over some of the hand's types, in another order, comes back over the hand's vocabulary."""
    td = make_dataset(n=6)
    stored = ["tip_pinch", "tripod", "lateral"]
    td["grasp_type"] = torch.eye(3)[torch.tensor([0, 1, 2, 0, 1, 2])]
    save_dataset(td, tmp_path / "ds", manifest_for(hand, grasp_types=stored))
    loaded, manifest = load_dataset(tmp_path / "ds", hand)
    assert manifest["grasp_types"] == GRASP_TYPES and manifest["grasp_types_on_disk"] == stored
    assert loaded["grasp_type"].shape == (6, len(GRASP_TYPES))
    assert [GRASP_TYPES[i] for i in loaded["grasp_type"].argmax(-1)] == stored * 2
    assert load_dataset(tmp_path / "ds")[1]["grasp_types"] == stored  # without a hand: the dataset's own
    save_dataset(td, tmp_path / "other", manifest_for(hand, grasp_types=["tip_pinch", "power_sphere", "lateral"]))
    with pytest.raises(DatasetError, match=r"grasp types \['power_sphere'\] are not declared by hand 'shadow'"):
        load_dataset(tmp_path / "other", hand)


def test_empty_dataset_rejected_on_save_and_load(tmp_path, hand):
    empty = make_dataset()[:0]
    with pytest.raises(DatasetError, match="empty dataset"):
        save_dataset(empty, tmp_path / "ds", manifest_for(hand))
    assert not (tmp_path / "ds").exists()
    save_dataset(make_dataset(), tmp_path / "ds", manifest_for(hand))
    shutil.rmtree(tmp_path / "ds" / "tensors")
    empty.memmap(tmp_path / "ds" / "tensors")
    with pytest.raises(DatasetError, match=f"{tmp_path / 'ds'}: empty dataset"):
        load_dataset(tmp_path / "ds")


def _set(key, value):
    def tamper(td):
        td[key] = value(td[key])
        return td
    return tamper


def _nan_at_grasp_3(t):
    t = t.clone()
    t[3, 0] = float("nan")
    return t


def _two_hot_at_grasp_4(t):
    t = t.clone()
    t[4, :] = 0
    t[4, :2] = 1
    return t


@pytest.mark.parametrize("tamper, field, grasp, problem", [
    (_set("posture", lambda t: t[:, :23].contiguous()), "posture", None, r"float32\[24\] per grasp, got float32\[23\]"),
    (_set("posture", lambda t: t.double()), "posture", None, "got float64"),
    (_set("posture", _nan_at_grasp_3), "posture", 3, "non-finite"),
    (_set("grasp_type", _two_hot_at_grasp_4), "grasp_type", 4, "not one-hot"),
    (_set("object_shape", lambda t: t * 0.5), "object_shape", 0, "not one-hot"),
    (_set("object_size", lambda t: t + 2), "object_size", 0, r"outside \[0, 1\]"),
    (_set("rotation", lambda t: t * 2), "rotation", 0, "not a unit quaternion"),
    (_set("object_id", lambda t: t + 5), "object_id", 0, "outside the 2 manifest objects"),
    (_set("verified", lambda t: t.float()), "verified", None, "expected bool"),
])
def test_schema_violations_name_field_and_grasp(tmp_path, hand, tamper, field, grasp, problem):
    with pytest.raises(DatasetError, match=problem) as e:
        save_dataset(tamper(make_dataset()), tmp_path / "ds", manifest_for(hand))
    where = f"grasp {grasp}, " if grasp is not None else ""
    assert f"{where}field '{field}'" in str(e.value) and str(tmp_path / "ds") in str(e.value)
    assert not (tmp_path / "ds").exists()


def test_missing_required_key_listed(tmp_path, hand):
    with pytest.raises(DatasetError, match=r"missing required fields \['object_shape'\]"):
        save_dataset(make_dataset().exclude("object_shape"), tmp_path / "ds", manifest_for(hand))


def test_load_detects_tampered_tensors_and_stale_manifest(tmp_path, hand):
    save_dataset(make_dataset(), tmp_path / "ds", manifest_for(hand))
    on_disk = TensorDict.load_memmap(tmp_path / "ds" / "tensors", mode="r+")
    on_disk["side_size"][0] += 0.01
    del on_disk
    with pytest.raises(DatasetError, match="do not match the fingerprint"):
        load_dataset(tmp_path / "ds")


@pytest.mark.parametrize("field, value, problem", [
    ("schema_version", SCHEMA_VERSION + 1, "reads schema version"),
    ("grasp_types", GRASP_TYPES[:3], r"grasp_type': expected float32\[3\] per grasp, got float32\[8\]"),
    ("grasp_types", "tripod", "non-empty list of distinct names"),
    ("object_shapes", list(reversed(OBJECT_SHAPES)), "one-hot encoding"),
    ("joints", ["robot0:WRJ1"], r"float32\[1\] per grasp, got float32\[24\]"),
])
def test_load_checks_manifest_against_tensors_and_vocabularies(tmp_path, hand, field, value, problem):
    save_dataset(make_dataset(), tmp_path / "ds", manifest_for(hand))
    manifest_file = tmp_path / "ds" / "manifest.json"
    manifest = json.loads(manifest_file.read_text())
    manifest[field] = value
    manifest_file.write_text(json.dumps(manifest))
    with pytest.raises(DatasetError, match=problem) as e:
        load_dataset(tmp_path / "ds")
    assert str(tmp_path / "ds") in str(e.value)


def test_load_of_non_dataset_is_clear(tmp_path):
    with pytest.raises(FileNotFoundError, match="no manifest.json"):
        load_dataset(tmp_path)
    (tmp_path / "manifest.json").write_text("{not json")
    with pytest.raises(DatasetError, match="manifest.json: not valid JSON"):
        load_dataset(tmp_path)


def test_summary_counts_ranges_and_verified(hand):
    td = make_dataset(n=16)
    td["grasp_size"] = torch.linspace(0.01, 0.16, 16)
    lines = summarize(td, manifest_for(hand)).splitlines()
    assert lines[0].startswith("hand shadow: 16 grasps, seed 7, generator synth-test")
    header, *rows = (re.split(r"\s{2,}", line.strip()) for line in lines[1:])
    table = {row[0]: dict(zip(header, row)) for row in rows}
    assert list(table) == GRASP_TYPES + ["total"]
    assert {"sphere/small", "box/large", "cylinder/medium", "grasp size (cm)", "verified"} <= set(header)
    # tripod is grasps 0 and 8: sphere/small and cylinder/medium, 1 and 9 cm, verified only grasp 8.
    tripod = table["tripod"]
    assert [tripod[c] for c in ("sphere/small", "cylinder/medium", "box/small", "total")] == ["1", "1", "0", "2"]
    assert tripod["grasp size (cm)"] == "1.0-9.0" and tripod["verified"] == "0.50"
    total = table["total"]
    assert total["total"] == "16" and total["grasp size (cm)"] == "1.0-16.0" and total["verified"] == f"{10 / 16:.2f}"
    assert sum(int(total[c]) for c in header[1:-3]) == 16
    assert "verified" not in summarize(td.exclude("verified"), manifest_for(hand))


def test_bundled_path_inside_package_and_clear_when_missing():
    path = bundled_dataset_path("shadow", must_exist=False)
    assert path.parts[-4:] == ("tensorsyn", "assets", "datasets", "shadow_precision")
    with pytest.raises(FileNotFoundError, match="launchers/datagen.py"):
        bundled_dataset_path("no_such_hand")
