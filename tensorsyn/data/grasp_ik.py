"""Batched grasp inverse kinematics: put a grasp type's contact segments on an object's surface.

For a batch of (grasp type, object, side) problems we optimise, jointly and with autograd through
:class:`~tensorsyn.hands.HandKinematics`, the hand posture and the object's pose in the hand frame so
that each contact point of the type lies on the object surface, on its side of the opposition axis,
with its pad normal facing the object; fingers that do not take part rest in the type's
characteristic pose (with small per-grasp noise, a person's repeat-to-repeat variation), and no
other hand point enters the object. The object's spin about its side axis (how the hand approaches it)
is the problem's ``spin`` (an operator's habit for that grasp, shared by its repeats) plus
``repeat_spin_noise``, or uniform in +-``spin_noise`` where a problem gives none. A second,
warm-started solve against the object shrunk by ``squeeze`` gives the commanded posture that presses the pads into the object, as a teleoperator closing a glove would.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from tensorsyn.hands import HandKinematics, HandSpec
from tensorsyn.rotations import quat_to_matrix, rotvec_to_matrix
from tensorsyn.hands.mjcf import joint_limits
from tensorsyn.objects import ObjectSpec, batched_normal, batched_sdf


@dataclass
class IKConfig:
    """Solver settings. Weights trade contact accuracy against the rest pose (units: m², rad²)."""

    iterations: int = 300
    squeeze_iterations: int = 120
    lr_posture: float = 0.08
    lr_position: float = 0.004
    lr_rotation: float = 0.05
    squeeze: float = 0.012
    w_surface: float = 1.0e4
    w_normal: float = 2.0
    w_side: float = 1.0e4
    w_balance: float = 2.0
    w_torque: float = 5000.0
    w_penetration: float = 1.0e4
    w_rest: float = 0.05
    rest_noise: float = 0.05
    spin_noise: float = 3.1416
    repeat_spin_noise: float = 0.05
    tol_surface: float = 0.002
    tol_normal: float = 0.6
    tol_penetration: float = 0.003
    contact_slack: float = 0.003
    tol_imbalance: float = 0.3
    tol_torque: float = 0.006


# The tolerance checks of a solved grasp, in the order of ``IKSolution.checks``: statistic -> its bound
# (``normal``: the worst pad normal must face the object by more than ``tol_normal``).
IK_CHECKS = {"surface": "tol_surface", "normal": "tol_normal", "penetration": "tol_penetration",
             "imbalance": "tol_imbalance", "torque": "tol_torque"}


@dataclass
class IKProblem:
    """A batch of grasp problems, one row per candidate grasp."""

    grasp_types: list[str]
    objects: list[ObjectSpec]
    sides: list[str]
    spin: torch.Tensor | None = None  # [B] rad, the habitual spin about the side axis; None: uniform per row


@dataclass
class IKSolution:
    posture: torch.Tensor  # [B, n_joints] posture touching the object
    command: torch.Tensor  # [B, n_joints] squeezed posture sent to the position actuators
    position: torch.Tensor  # [B, 3] object centre, hand frame
    rotation: torch.Tensor  # [B, 3, 3] object rotation, hand frame
    feasible: torch.Tensor  # [B] bool: all tolerances met
    checks: torch.Tensor  # [B, len(IK_CHECKS)] bool: within each of the IK_CHECKS tolerances
    surface_error: torch.Tensor  # [B] worst contact-point distance to the surface (m)
    normal_alignment: torch.Tensor  # [B] worst pad-normal alignment (-1 = facing the object)
    imbalance: torch.Tensor  # [B] norm of the sum of the two sides' mean pad normals (0 = antipodal)
    torque: torch.Tensor  # [B] net torque of a unit squeeze about the object centre (m)
    penetration: torch.Tensor  # [B] deepest collision-capsule penetration at the contact posture (m)


def _rotation_between(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Rotation matrices [B,3,3] turning unit vectors a [B,3] onto b [B,3]."""
    v = torch.linalg.cross(a, b)
    c = (a * b).sum(-1)
    s = v.norm(dim=-1).clamp(min=1e-9)
    axis = v / s[:, None]
    # Antiparallel vectors: any perpendicular axis.
    perp = torch.linalg.cross(a, torch.tensor([1.0, 0.0, 0.0], dtype=a.dtype).expand_as(a))
    perp = torch.where(perp.norm(dim=-1, keepdim=True) < 1e-6,
                       torch.linalg.cross(a, torch.tensor([0.0, 1.0, 0.0], dtype=a.dtype).expand_as(a)), perp)
    axis = torch.where((s < 1e-6)[:, None], perp / perp.norm(dim=-1, keepdim=True), axis)
    return rotvec_to_matrix(axis * torch.atan2(s, c)[:, None])


class GraspIK:
    """Solves :class:`IKProblem` batches for one hand."""

    def __init__(self, hand: HandSpec, config: IKConfig | None = None):
        self.hand = hand
        self.cfg = config or IKConfig()
        self.fk = HandKinematics(hand)
        self.limits = joint_limits(hand).double()
        coupled = set(hand.coupled)
        self.free = [i for i, j in enumerate(hand.joints) if j not in coupled and j not in set(hand.fixed_joints)]
        self.point_names = self.fk.point_names
        self._collision_samples(hand)

    def _collision_samples(self, hand: HandSpec) -> None:
        """Points on the axes of the hand's collision capsules (sphere centres, box corners), with radii.

        These keep every segment out of the object: the designated contact segments too at the
        contact posture (they touch, within ``contact_slack``), all but those when squeezing. Other
        collision geoms (meshes above the palm, like the Shadow forearm's) are left to physics."""
        import mujoco
        import numpy as np

        from tensorsyn.hands.mjcf import hand_model

        model = hand_model(hand)
        contact_geoms = {p.geom for p in hand.contact_points.values()}
        bodies, local, radius, geom_names = [], [], [], []
        for g in range(model.ngeom):
            if model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0:
                continue
            rot = quat_to_matrix(torch.as_tensor(model.geom_quat[g], dtype=torch.float64))
            pos = torch.as_tensor(model.geom_pos[g], dtype=torch.float64)
            size = model.geom_size[g]
            if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE:
                offsets = [(0, 0, t * size[1]) for t in (-1.0, -0.5, 0.0, 0.5, 1.0)]
                r = float(size[0])
            elif model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX:
                offsets = [tuple(np.array(c) * size) for c in np.stack(np.meshgrid(*[[-1, 0, 1]] * 3), -1).reshape(-1, 3)]
                r = 0.0
            elif model.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE:
                offsets, r = [(0.0, 0.0, 0.0)], float(size[0])
            else:
                continue
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g)
            for o in offsets:
                bodies.append(int(model.geom_bodyid[g]))
                local.append(pos + rot @ torch.tensor(o, dtype=torch.float64))
                radius.append(r)
                geom_names.append(name)
        if not local:
            raise ValueError(f"hand {hand.name!r}: no collision capsule, box or sphere in {hand.mjcf_path} (after "
                             f"fitting its mesh collision geoms) for the grasp IK to keep out of the object")
        self.sample_body = bodies
        self.sample_local = torch.stack(local)
        self.sample_radius = torch.tensor(radius, dtype=torch.float64)
        self.sample_geom = geom_names
        self.contact_geom_names = contact_geoms

    def _posture(self, u: torch.Tensor) -> torch.Tensor:
        lo, hi = self.limits[self.free, 0], self.limits[self.free, 1]
        q = torch.zeros(u.shape[0], self.hand.n_joints, dtype=u.dtype)
        q[:, self.free] = lo + (hi - lo) * torch.sigmoid(u)
        return self.hand.apply_coupling(q)

    def _logits(self, q: torch.Tensor) -> torch.Tensor:
        lo, hi = self.limits[self.free, 0], self.limits[self.free, 1]
        x = ((q[:, self.free] - lo) / (hi - lo)).clamp(0.02, 0.98)
        return torch.log(x / (1 - x))

    def _tables(self, problem: IKProblem, generator: torch.Generator):
        B, P = len(problem.objects), len(self.point_names)
        side = torch.zeros(B, P, dtype=torch.float64)
        rest = torch.zeros(B, self.hand.n_joints, dtype=torch.float64)
        rest_w = torch.zeros(B, self.hand.n_joints, dtype=torch.float64)
        for b, (t, obj) in enumerate(zip(problem.grasp_types, problem.objects)):
            spec = self.hand.grasp_type_specs[t]
            for name, s in spec.contacts.items():
                side[b, self.point_names.index(name)] = s
            for j, v in spec.rest.items():
                rest[b, self.hand.joint_index(j)] = v
                rest_w[b, self.hand.joint_index(j)] = 1.0
        rest = rest + self.cfg.rest_noise * torch.randn(rest.shape, generator=generator, dtype=torch.float64) * rest_w
        rest = torch.maximum(torch.minimum(rest, self.limits[:, 1]), self.limits[:, 0])
        shape = torch.tensor([o.shape_index for o in problem.objects])
        size = torch.stack([o.size_vector() for o in problem.objects])
        axis = torch.stack([o.side_axis(s) for o, s in zip(problem.objects, problem.sides)])
        width = torch.tensor([o.side_width(s) for o, s in zip(problem.objects, problem.sides)], dtype=torch.float64)
        return side, rest, rest_w, shape, size, axis, width

    def _active_geoms(self, side: torch.Tensor) -> torch.Tensor:
        """[B, n_samples] True where a collision sample belongs to one of the candidate's contact geoms."""
        point_geom = [self.hand.contact_points[n].geom for n in self.point_names]
        same = torch.tensor([[pg == sg for sg in self.sample_geom] for pg in point_geom], dtype=torch.float64)
        return ((side != 0).double() @ same) > 0

    def _energy(self, q, pos, rot, side, rest, rest_w, shape, size, axis, width, inflate, active, squeezing):
        rot_b, pos_b = self.fk.body_frames(q)
        pts, normals = self.fk.points_from_frames(rot_b, pos_b)
        to_object = lambda x: ((x - pos[:, None, :]).unsqueeze(-2) @ rot.unsqueeze(1)).squeeze(-2)  # R^T (x - c)
        local = to_object(pts)
        local_n = (normals.unsqueeze(-2) @ rot.unsqueeze(1)).squeeze(-2)
        shp, sz = shape[:, None].expand(local.shape[:2]), size[:, None, :].expand(local.shape)
        d = batched_sdf(shp, sz, local) + inflate
        contact = side != 0
        outward = batched_normal(shp, sz, local)
        along = (local * axis[:, None, :]).sum(-1) * side  # positive on the contact's own side
        # Collision capsules stay outside the object; the designated contact segments may sink in by
        # `contact_slack` at the contact posture and are free while squeezing.
        samples = pos_b[:, self.sample_body] + (rot_b[:, self.sample_body] @ self.sample_local.unsqueeze(-1)).squeeze(-1)
        s_local = to_object(samples)
        clearance = batched_sdf(shape[:, None].expand(s_local.shape[:2]), size[:, None, :].expand(s_local.shape), s_local) - self.sample_radius
        if squeezing:  # the contact segments press into the object by design
            clearance = torch.where(active, torch.full_like(clearance, 1.0), clearance)
        else:
            clearance = clearance + self.cfg.contact_slack * active
        # Wrench balance of a squeeze with equal shares per side (a unit push along each pad normal,
        # split over the side's pads): no net force (antipodal normals) and no net torque about the
        # object centre (the pushes are collinear), or the squeeze twists the object out of the grasp.
        per_side = lambda sgn, x: ((side == sgn)[..., None] * x).sum(1) / (side == sgn).sum(1, keepdim=True).clamp(min=1)
        imbalance = (per_side(1, normals) + per_side(-1, normals)).norm(dim=-1)
        moment = torch.linalg.cross(pts - pos[:, None, :], normals, dim=-1)
        torque = (per_side(1, moment) + per_side(-1, moment)).norm(dim=-1)
        c = self.cfg
        energy = (c.w_balance * imbalance**2 + c.w_torque * torque**2
                  + c.w_surface * (contact * d**2).sum(-1)
                  + c.w_normal * (contact * (1 + (local_n * outward).sum(-1))).sum(-1)
                  + c.w_side * (contact * torch.relu(0.25 * width[:, None] - along) ** 2).sum(-1)
                  + c.w_penetration * (torch.relu(0.001 - clearance) ** 2).sum(-1)
                  + c.w_rest * (rest_w * (q - rest) ** 2).sum(-1))
        stats = {
            "surface": (contact * d.abs()).amax(-1),
            "normal": torch.where(contact, (local_n * outward).sum(-1), torch.full_like(d, -1.0)).amax(-1),
            "penetration": torch.relu(-clearance).amax(-1),
            "imbalance": imbalance,
            "torque": torque,
        }
        return energy, stats

    def solve(self, problem: IKProblem, generator: torch.Generator) -> IKSolution:
        cfg = self.cfg
        side, rest, rest_w, shape, size, axis, width = self._tables(problem, generator)
        B = side.shape[0]
        active = self._active_geoms(side)
        # Start: the rest pose (contact fingers half closed), object midway between the centroids of
        # the two virtual fingers' contact points, its side axis along their direction, random spin.
        q0 = 0.5 * (self.limits[:, 0] + self.limits[:, 1]).expand(B, -1).clone()
        q0 = torch.where(rest_w > 0, rest, q0)
        q0 = self.hand.apply_coupling(q0)
        q0[:, [self.hand.joint_index(j) for j in self.hand.fixed_joints]] = 0.0
        with torch.no_grad():
            pts, _ = self.fk.points(q0)
            centroid = lambda sgn: ((side == sgn)[..., None] * pts).sum(1) / (side == sgn).sum(1, keepdim=True)
            a, b = centroid(-1), centroid(1)
            direction = (b - a) / (b - a).norm(dim=-1, keepdim=True)
            rot0 = _rotation_between(axis, direction)
            if problem.spin is None:
                spin = cfg.spin_noise * (2 * torch.rand(B, generator=generator, dtype=torch.float64) - 1)
            else:
                spin = problem.spin.double() + cfg.repeat_spin_noise * torch.randn(B, generator=generator, dtype=torch.float64)
            rot0 = rot0 @ rotvec_to_matrix(axis * spin[:, None])
            pos0 = 0.5 * (a + b)
        u = self._logits(q0).requires_grad_(True)
        dpos = torch.zeros(B, 3, dtype=torch.float64, requires_grad=True)
        omega = torch.zeros(B, 3, dtype=torch.float64, requires_grad=True)

        def pose():
            return pos0 + dpos, rot0 @ rotvec_to_matrix(omega)

        opt = torch.optim.Adam([{"params": [u], "lr": cfg.lr_posture}, {"params": [dpos], "lr": cfg.lr_position},
                                {"params": [omega], "lr": cfg.lr_rotation}])
        for _ in range(cfg.iterations):
            opt.zero_grad()
            pos, rot = pose()
            energy, _ = self._energy(self._posture(u), pos, rot, side, rest, rest_w, shape, size, axis, width, 0.0, active, False)
            energy.sum().backward()
            opt.step()
        with torch.no_grad():
            pos, rot = pose()
            q_contact = self._posture(u)
            _, stats = self._energy(q_contact, pos, rot, side, rest, rest_w, shape, size, axis, width, 0.0, active, False)
        # Squeeze: same object pose, surface moved inward by `squeeze`.
        u2 = u.detach().clone().requires_grad_(True)
        opt2 = torch.optim.Adam([u2], lr=cfg.lr_posture * 0.5)
        for _ in range(cfg.squeeze_iterations):
            opt2.zero_grad()
            energy, _ = self._energy(self._posture(u2), pos, rot, side, rest, rest_w, shape, size, axis, width, cfg.squeeze, active, True)
            energy.sum().backward()
            opt2.step()
        with torch.no_grad():
            q_command = self._posture(u2)
        checks = torch.stack([stats[k] < (-cfg.tol_normal if k == "normal" else getattr(cfg, tol))
                              for k, tol in IK_CHECKS.items()], -1)
        return IKSolution(q_contact.float(), q_command.float(), pos.float(), rot.float(), checks.all(-1), checks,
                          stats["surface"].float(), stats["normal"].float(), stats["imbalance"].float(),
                          stats["torque"].float(), stats["penetration"].float())
