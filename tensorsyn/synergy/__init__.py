"""Synergy models (PCA, AE, VAE, cVAE, BC-GP-LVM), their metrics and regrasp trajectories.

Every model is a :class:`SynergyModel`: ``fit(td, seed=...)``, tensor ``encode``/``decode`` and
TensorDict ``encoder``/``decoder`` modules with the keys of docs/design.md ("The one interface"), ``save(run_dir)`` and
:func:`load`. Build one from config with ``hydra.utils.instantiate(cfg.model, hand=hand)``.
"""

from tensorsyn.synergy.autoencoder import AE, CVAE, VAE
from tensorsyn.synergy.base import JointLayout, SynergyModel, UnsupportedFit
from tensorsyn.synergy.checkpoint import load
from tensorsyn.synergy.conditioner import Conditioner, condition_tensor
from tensorsyn.synergy.gplvm import BCGPLVM
from tensorsyn.synergy.keys import CONDITION, SYNERGY_LOC, SYNERGY_SCALE, SYNERGY_Z, TRAJECTORY
from tensorsyn.synergy.metrics import (
    ReconstructionError,
    Smoothness,
    grid_smoothness,
    latent_grid,
    reconstruction_error,
    smoothness,
)
from tensorsyn.synergy.pca import PCA
from tensorsyn.synergy.trajectory import RegraspTrajectory, interpolate, joint_interpolation

__all__ = [
    "AE", "BCGPLVM", "CVAE", "PCA", "VAE", "SynergyModel", "JointLayout", "UnsupportedFit", "load",
    "Conditioner", "condition_tensor",
    "CONDITION", "SYNERGY_LOC", "SYNERGY_SCALE", "SYNERGY_Z", "TRAJECTORY",
    "ReconstructionError", "Smoothness", "reconstruction_error", "smoothness", "latent_grid", "grid_smoothness",
    "RegraspTrajectory", "interpolate", "joint_interpolation",
]
