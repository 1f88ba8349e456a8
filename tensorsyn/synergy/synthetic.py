"""Grasp-like datasets with a known latent structure, for tests, benchmarks and sanity checks.

Postures are a fixed smooth nonlinear function of a latent point u in [0, 1]^d plus an offset set
by the object size and shape labels, so a good model must recover u's ordering and a conditioned
model must explain the size offset. Nothing here is physically plausible: use the datagen launcher
for real grasps.
"""

from __future__ import annotations

import torch
from tensordict import TensorDict

from tensorsyn.data import schema as S

LATENT = "latent"  # the true latent point, stored alongside the schema keys


def synthetic_grasps(
    hand, n: int, *, latent_dim: int = 2, size_effect: float = 0.3, noise: float = 0.0, seed: int = 0
) -> TensorDict:
    """TensorDict [n] with the dataset schema's label keys, ``posture`` (radians, ``hand``'s joints)
    and ``latent`` [n, d]; ``grasp_type`` is a random one-hot over ``hand.grasp_type_names``.

    posture = 0.7 + 0.5 tanh(u A + sin(pi u) B) + size_effect * object_size * s + 0.05 shape C + noise,
    with A, B, s, C fixed random matrices (seeded). ``size_effect=0`` makes the labels irrelevant.
    """
    n_joints, n_types = len(hand.joints), len(hand.grasp_type_names)
    g = torch.Generator().manual_seed(seed)
    a = torch.randn(latent_dim, n_joints, generator=g)
    b = torch.randn(latent_dim, n_joints, generator=g)
    s = torch.randn(n_joints, generator=g)
    c = torch.randn(len(S.OBJECT_SHAPES), n_joints, generator=g)
    u = torch.rand(n, latent_dim, generator=g)
    shape = torch.nn.functional.one_hot(torch.randint(len(S.OBJECT_SHAPES), (n,), generator=g), len(S.OBJECT_SHAPES))
    grasp_type = torch.nn.functional.one_hot(torch.randint(n_types, (n,), generator=g), n_types)
    size = torch.randint(3, (n,), generator=g) / 2
    posture = 0.7 + 0.5 * torch.tanh(u @ a + torch.sin(torch.pi * u) @ b)
    posture = posture + size_effect * size[:, None] * s + 0.05 * shape.float() @ c
    posture = posture + noise * torch.randn(n, n_joints, generator=g)
    side = 0.02 + 0.06 * size
    return TensorDict(
        {
            S.POSTURE: posture.float(),
            S.GRASP_TYPE: grasp_type.float(),
            S.OBJECT_SHAPE: shape.float(),
            S.OBJECT_SIZE: size.float(),
            S.SIDE_SIZE: side.float(),
            S.GRASP_SIZE: (side + 0.005 * torch.rand(n, generator=g)).float(),
            LATENT: u,
        },
        batch_size=[n],
    )
