"""Grasp IK quality statistics: the squeeze's wrench balance and the contact segments' penetration
are measured on the solved posture and gate feasibility (a twisting or sunk-in grasp is rejected)."""

import dataclasses

import pytest
import torch
from omegaconf import OmegaConf
from hydra.utils import instantiate

from tensorsyn.data.grasp_ik import GraspIK, IKProblem
from tensorsyn.hands import HandKinematics

from conftest import CONF


@pytest.fixture(scope="module")
def solved(shadow, thesis_objects, one_thread):
    ik_cfg = instantiate(OmegaConf.load(CONF / "datagen.yaml").dataset).ik
    obj = thesis_objects["box_medium"]
    problem = IKProblem(["tripod"] * 6 + ["tip_pinch"] * 6, [obj] * 12, ["y"] * 12)
    solution = GraspIK(shadow, ik_cfg).solve(problem, torch.Generator().manual_seed(0))
    return ik_cfg, problem, solution


def test_torque_statistic_is_the_net_moment_of_a_unit_squeeze(solved, shadow):
    """Recomputed from forward kinematics: per side, the mean of (p - c) x n over the type's pads."""
    _, problem, sol = solved
    pts, normals = HandKinematics(shadow).points(sol.posture.double())
    names = HandKinematics(shadow).point_names
    for b, grasp_type in enumerate(problem.grasp_types):
        contacts = shadow.grasp_type_specs[grasp_type].contacts
        net = torch.zeros(3, dtype=torch.float64)
        for sgn in (-1, 1):
            idx = [names.index(p) for p, s in contacts.items() if s == sgn]
            net += torch.linalg.cross(pts[b, idx] - sol.position[b].double(), normals[b, idx], dim=-1).mean(0)
        assert sol.torque[b].item() == pytest.approx(net.norm().item(), abs=1e-5)


def test_feasibility_is_gated_by_torque_and_penetration(solved):
    ik_cfg, _, sol = solved
    assert sol.feasible.any(), "the default tolerances admit some box grasps"
    assert (sol.torque[sol.feasible] < ik_cfg.tol_torque).all()
    assert (sol.penetration[sol.feasible] < ik_cfg.tol_penetration).all()


def test_each_check_is_its_statistic_within_its_tolerance(solved):
    """The rejection reasons are explicit: one column per IK check, feasible = all of them."""
    from tensorsyn.data.grasp_ik import IK_CHECKS

    ik_cfg, _, sol = solved
    stats = {"surface": sol.surface_error, "normal": -sol.normal_alignment, "penetration": sol.penetration,
             "imbalance": sol.imbalance, "torque": sol.torque}
    bounds = {k: getattr(ik_cfg, tol) for k, tol in IK_CHECKS.items()}
    for j, check in enumerate(IK_CHECKS):
        within = stats[check] > bounds[check] if check == "normal" else stats[check] < bounds[check]
        assert torch.equal(sol.checks[:, j], within), check
    assert torch.equal(sol.feasible, sol.checks.all(-1)) and not sol.checks.all()  # some try fails some check


def test_a_tighter_torque_tolerance_rejects_twisting_grasps(shadow, thesis_objects, one_thread, solved):
    ik_cfg, problem, loose = solved
    strict = dataclasses.replace(ik_cfg, tol_torque=1e-7)
    sol = GraspIK(shadow, strict).solve(problem, torch.Generator().manual_seed(0))
    assert not sol.feasible.any()
    assert torch.equal(sol.torque, loose.torque)  # same solve, only the gate moved
