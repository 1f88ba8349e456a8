"""Grasp datasets: the schema, storing and loading datasets, and importing a user's own grasp files."""

from tensorsyn.data.loaders import load_dataset_config, load_grasps, write_grasps_csv
from tensorsyn.data.store import (
    DatasetError,
    bundled_dataset_path,
    dataset_fingerprint,
    load_dataset,
    save_dataset,
    summarize,
)

__all__ = [
    "DatasetError",
    "bundled_dataset_path",
    "dataset_fingerprint",
    "load_dataset",
    "load_dataset_config",
    "load_grasps",
    "save_dataset",
    "summarize",
    "write_grasps_csv",
]
