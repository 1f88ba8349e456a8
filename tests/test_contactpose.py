"""ContactPose loader on a small fixture written here in the dataset's on-disk layout."""

import json

import numpy as np
import pytest
import torch

from tensorsyn.data.contactpose import (INTENT, KEYPOINTS, OBJECT_ID, OBJECT_POSITION, OBJECT_ROTATION, PARTICIPANT,
                                        load_contactpose)
from tensorsyn.data.demonstrations import generate_demonstrations
from tensorsyn.data.store import DatasetError
from tensorsyn.rotations import quat_to_matrix

Q90Z = [np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)]   # 90 degrees about z, (w, x, y, z)


def pose(t, q=(1.0, 0.0, 0.0, 0.0)):
    return {"translation": list(map(float, t)), "rotation": list(map(float, q))}


def write_session(root, p, intent, obj, joints_right, moving=False, hTo=None, oTw=None, left=None):
    d = root / f"full{p}_{intent}" / obj
    d.mkdir(parents=True)
    hands = [{"valid": left is not None, "moving": False, "joints": (left if left is not None else np.zeros((21, 3))).tolist()},
             {"valid": True, "moving": moving, "joints": np.asarray(joints_right).tolist()}]
    frame = {"hTo": [pose((0, 0, 0)), hTo or pose((0, 0, 0))], "oTw": oTw or pose((0, 0, 0)), "object_pose_optimized": True}
    (d / "annotations.json").write_text(json.dumps({"hands": hands, "frames": [frame], "cameras": {}}))


@pytest.fixture
def fixture_root(tmp_path):
    rng = np.random.default_rng(0)
    j = {k: rng.normal(0, 0.05, (21, 3)) for k in ("a", "b", "c", "d")}
    write_session(tmp_path, 1, "use", "hammer", j["a"], oTw=pose((0.1, 0.2, 0.3)))
    write_session(tmp_path, 1, "handoff", "hammer", j["b"], moving=True, hTo=pose((0.0, 0.0, 0.5), Q90Z))
    write_session(tmp_path, 2, "use", "mug", j["c"], left=j["d"])
    (tmp_path / "object_marker_locations").mkdir()  # other ContactPose folders are ignored
    return tmp_path, j


def test_loads_every_grasp_in_the_object_frame(fixture_root):
    root, j = fixture_root
    td, names = load_contactpose(root)
    assert names == ["hammer", "mug"] and td.batch_size == (3,)
    assert td[PARTICIPANT].tolist() == [1, 1, 2]
    assert td[INTENT].argmax(-1).tolist() == [1, 0, 0]          # handoff session sorts first
    assert td[OBJECT_ID].tolist() == [0, 0, 1]
    # a static hand's joints are already in the object frame
    assert torch.allclose(td[KEYPOINTS][1], torch.as_tensor(j["a"], dtype=torch.float32))
    # a moving hand's joints are moved by inv(hTo): x_o = R^T (x_h - t)
    r, t = quat_to_matrix(Q90Z), np.array([0.0, 0.0, 0.5])
    assert torch.allclose(td[KEYPOINTS][0], torch.as_tensor((j["b"] - t) @ r, dtype=torch.float32), atol=1e-6)
    # the object's world pose is inv(oTw)
    assert torch.allclose(td[OBJECT_POSITION][1], torch.tensor([-0.1, -0.2, -0.3]))
    assert torch.allclose(td[OBJECT_ROTATION][1].abs(), torch.tensor([1.0, 0, 0, 0]))


def test_filters_and_left_hands(fixture_root):
    root, j = fixture_root
    td, names = load_contactpose(root, objects=["mug"], hands=("left", "right"))
    assert names == ["mug"] and td.batch_size == (2,)
    td, _ = load_contactpose(root, participants=[1], intents=["use"])
    assert td.batch_size == (1,)
    with pytest.raises(DatasetError, match="no grasps"):
        load_contactpose(root, objects=["bowl"])


def test_bad_files_are_named(tmp_path):
    write_session(tmp_path, 3, "use", "hammer", np.zeros((20, 3)))
    with pytest.raises(DatasetError, match="full3_use/hammer/annotations.json.*21x3"):
        load_contactpose(tmp_path)
    with pytest.raises(DatasetError, match="no such directory"):
        load_contactpose(tmp_path / "missing")


def test_demonstrations_share_the_schema(fixture_root):
    real, _ = load_contactpose(fixture_root[0])
    demo, names = generate_demonstrations(("hammer", "bulb"), n_participants=3, grasps_per_session=2)
    assert set(demo.keys()) == set(real.keys())
    assert demo.batch_size == (3 * 2 * 2 * 2,) and names == ["hammer", "bulb"]
    for key in real.keys():
        assert demo[key].shape[1:] == real[key].shape[1:] and demo[key].dtype == real[key].dtype
