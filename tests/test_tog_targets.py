"""Grasp targets: k-means on a fixture with known clusters, intents by majority, on the demonstrations."""

import numpy as np
import pytest
import torch
from tensordict import TensorDict

from tensorsyn.data.contactpose import INTENT, KEYPOINTS, OBJECT_ID
from tensorsyn.data.demonstrations import TIPS, generate_demonstrations
from tensorsyn.rl.targets import grasp_points, grasp_targets, intent_targets, kmeans


def blobs(n=60, seed=0, swap=False):
    """Two blobs 10 cm apart; 80% of the blob at +x is 'handoff' (1), 80% of the other 'use' (0)."""
    g = torch.Generator().manual_seed(seed)
    a = torch.tensor([0.0, 0.0, 0.0]) + 0.01 * torch.randn(n, 3, generator=g)
    b = torch.tensor([0.1, 0.02, 0.0]) + 0.01 * torch.randn(n, 3, generator=g)
    intent_a = (torch.rand(n, generator=g) < 0.2).long()
    intent_b = (torch.rand(n, generator=g) < 0.8).long()
    points, intent = torch.cat([a, b]), torch.cat([intent_a, intent_b])
    return (points.flip(0), intent.flip(0)) if swap else (points, intent)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_kmeans_finds_the_known_clusters(seed):
    points, _ = blobs(seed=seed)
    centres, labels = kmeans(points, 2, seed=seed)
    truth = torch.tensor([[0.0, 0.0, 0.0], [0.1, 0.02, 0.0]])
    order = torch.cdist(truth, centres).argmin(1)
    assert torch.cdist(truth, centres[order]).diagonal().max() < 0.005
    assert (labels[:60] == order[0]).all() and (labels[60:] == order[1]).all()


@pytest.mark.parametrize("swap", [False, True])
def test_clusters_take_their_majority_intent(swap):
    points, intent = blobs(swap=swap)
    targets, _ = intent_targets(points, intent)
    assert torch.allclose(targets[0], torch.zeros(3), atol=0.005)             # use
    assert torch.allclose(targets[1], torch.tensor([0.1, 0.02, 0.0]), atol=0.005)  # handoff


def test_grasp_point_is_the_mean_of_three_fingertips():
    kp = torch.zeros(2, 21, 3)
    kp[:, TIPS[0]] = 1.0
    kp[:, TIPS[1]] = 2.0
    kp[:, TIPS[2]] = 3.0
    kp[:, 20] = 100.0  # the little finger does not count
    assert torch.allclose(grasp_points(kp), torch.full((2, 3), 2.0))


def test_demonstration_targets_sit_on_the_intended_parts():
    grasps, names = generate_demonstrations(("hammer", "flashlight"), n_participants=12, grasps_per_session=2)
    targets = grasp_targets(grasps, names)
    use, handoff = targets["hammer"].numpy()
    assert abs(use[0]) < 0.03                 # on the handle, centred at x = 0
    assert abs(handoff[0] - 0.12) < 0.03      # on the head, at x = 0.12
    assert targets["flashlight"][1, 0] > targets["flashlight"][0, 0] + 0.05


def test_too_few_grasps_is_an_error():
    td = TensorDict({KEYPOINTS: torch.zeros(1, 21, 3), INTENT: torch.tensor([[1.0, 0.0]]),
                     OBJECT_ID: torch.tensor([0])}, batch_size=[1])
    with pytest.raises(ValueError, match="'hammer'"):
        grasp_targets(td, ["hammer"])
    assert np.isfinite(grasp_points(td[KEYPOINTS]).numpy()).all()
