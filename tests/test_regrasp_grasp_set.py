"""Which grasps the regrasp pairs up: the grasp-set configs (conf/grasp_set/) select by object side,
grasp types and selection rule from the bundled dataset."""

from collections import Counter
from pathlib import Path

import pytest
import torch
from hydra.utils import instantiate
from omegaconf import OmegaConf

from tensorsyn.data import DatasetError, bundled_dataset_path, load_dataset, schema
from tensorsyn.regrasp.grasps import GraspSet, select_grasps, thumb_opposed

CONF = Path(__file__).resolve().parents[1] / "conf" / "grasp_set"


@pytest.fixture(scope="module")
def dataset(shadow):
    return load_dataset(bundled_dataset_path(shadow.name), shadow)


def _types(td, rows, shadow):
    return schema.decode(td[schema.GRASP_TYPE][rows], shadow.grasp_type_names)


def test_grasp_types_restrict_the_set_and_round_robin_balances_them(dataset, shadow):
    td, manifest = dataset
    wanted = ["lateral", "lateral_tripod"]
    rows = GraspSet(grasp_types=wanted, n_grasps=6).select(td, manifest)
    counts = Counter(_types(td, rows, shadow))
    assert set(counts) == set(wanted) and max(counts.values()) - min(counts.values()) <= 1
    assert td[schema.VERIFIED][rows].all()
    box = [o["name"] for o in manifest["objects"]].index("box_large")
    assert (td[schema.OBJECT_ID][rows] == box).all() and (td[schema.SIDE_ID][rows] == 0).all()  # side x
    first = GraspSet(grasp_types=wanted, n_grasps=6, selection="dataset_order").select(td, manifest)
    mask = torch.isin(td[schema.GRASP_TYPE].argmax(-1), torch.tensor([shadow.grasp_type_names.index(t) for t in wanted]))
    candidates = torch.nonzero(mask & td[schema.VERIFIED] & (td[schema.OBJECT_ID] == box) & (td[schema.SIDE_ID] == 0)).flatten()
    assert torch.equal(first, candidates[:6])


def test_the_shipped_sets(dataset, shadow):
    """The default set leaves out the grasp without thumb opposition; the thesis-like set is
    round-robin over every type the dataset has on the box's large side."""
    td, manifest = dataset
    default = instantiate(OmegaConf.load(CONF / "default.yaml"))
    thesis = instantiate(OmegaConf.load(CONF / "thesis_round_robin.yaml"))
    d_types, t_types = _types(td, default.select(td, manifest), shadow), _types(td, thesis.select(td, manifest), shadow)
    assert len(d_types) == default.n_grasps and all(thumb_opposed(shadow, t) for t in d_types)
    assert len(t_types) == thesis.n_grasps == 16 and thesis.grasp_types is None
    assert torch.equal(thesis.select(td, manifest), select_grasps(td, manifest, "box_large", "x", 16))


def test_bad_grasp_sets_name_the_field(dataset):
    td, manifest = dataset
    with pytest.raises(ValueError, match="grasp_set.grasp_types"):
        GraspSet(grasp_types=["power_grip"]).select(td, manifest)
    with pytest.raises(DatasetError, match="grasp_set.n_grasps=500"):
        GraspSet(n_grasps=500).select(td, manifest)
    with pytest.raises(ValueError, match="grasp_set.selection"):
        GraspSet(selection="random")
