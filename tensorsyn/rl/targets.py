"""Grasp targets per object and intent from human grasps (thesis 6.1.1).

Each grasp gives a point: the mean of its thumb, index and middle fingertips in the object frame.
The points of one object are split into two k-means clusters; each cluster takes the intent that
most of its grasps had (the assignment of intents to clusters that agrees with the most grasps,
which is the majority label whenever the two majorities differ), and its centre is that intent's target.
"""

from __future__ import annotations

import torch
from tensordict import TensorDict

from tensorsyn.data.contactpose import INTENT, KEYPOINTS, OBJECT_ID
from tensorsyn.data.demonstrations import TIPS
from tensorsyn.tools import INTENTS


def grasp_points(keypoints: torch.Tensor) -> torch.Tensor:
    """[..., 3]: mean of the thumb, index and middle fingertip keypoints [..., 21, 3]."""
    return keypoints[..., list(TIPS), :].mean(-2)


def kmeans(points: torch.Tensor, k: int = 2, iters: int = 100, seed: int = 0) -> tuple[torch.Tensor, torch.Tensor]:
    """(centres [k, d], labels [n]) by Lloyd's algorithm from a k-means++ start; deterministic per seed."""
    if points.shape[0] < k:
        raise ValueError(f"kmeans: {points.shape[0]} points for {k} clusters")
    g = torch.Generator().manual_seed(seed)
    points = points.double()
    centres = points[torch.randint(len(points), (1,), generator=g)]
    while len(centres) < k:
        d2 = torch.cdist(points, centres).min(1).values.pow(2)
        centres = torch.cat([centres, points[torch.multinomial(d2 / d2.sum(), 1, generator=g)]])
    for _ in range(iters):
        labels = torch.cdist(points, centres).argmin(1)
        new = torch.stack([points[labels == j].mean(0) if (labels == j).any() else centres[j] for j in range(k)])
        if torch.allclose(new, centres):
            break
        centres = new
    return centres.float(), torch.cdist(points, centres).argmin(1)


def intent_targets(points: torch.Tensor, intent: torch.Tensor, seed: int = 0) -> tuple[torch.Tensor, torch.Tensor]:
    """(targets [2, 3] in INTENTS order, cluster labels [n]) for one object's grasp points and intent ids."""
    centres, labels = kmeans(points, 2, seed=seed)
    agree = [int(((labels == c) & (intent == i)).sum()) for c in range(2) for i in range(2)]
    straight = agree[0] + agree[3]   # cluster 0 -> intent 0, cluster 1 -> intent 1
    crossed = agree[1] + agree[2]
    order = [0, 1] if straight >= crossed else [1, 0]
    return centres[order], labels


def grasp_targets(grasps: TensorDict, object_names: list[str], seed: int = 0) -> dict[str, torch.Tensor]:
    """Object name -> targets [2, 3] (use, handoff) in that object's frame (m)."""
    points = grasp_points(grasps[KEYPOINTS])
    intent = grasps[INTENT].argmax(-1)
    out = {}
    for i, name in enumerate(object_names):
        rows = grasps[OBJECT_ID] == i
        if rows.sum() < 2:
            raise ValueError(f"object {name!r}: {int(rows.sum())} grasps, need at least 2 for two targets")
        out[name] = intent_targets(points[rows], intent[rows], seed)[0]
    return out


__all__ = ["INTENTS", "grasp_points", "kmeans", "intent_targets", "grasp_targets"]
