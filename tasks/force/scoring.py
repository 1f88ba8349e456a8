"""What an episode's driver reads from the world to score it: contacts, noise-free measurements, targets."""

from __future__ import annotations

import numpy as np


def hand_prop_contacts(scene, data):
    """The contacts between the prop and the hand, in ``data``'s contact list."""
    g, hand = scene.object_geom_id, scene.hand_geom_ids
    for i in range(data.ncon):
        c = data.contact[i]
        if (c.geom1 == g and c.geom2 in hand) or (c.geom2 == g and c.geom1 in hand):
            yield c


def penetration(scene, data) -> float:
    """Deepest hand-prop penetration (m) in the current state."""
    return max([-float(c.dist) for c in hand_prop_contacts(scene, data)], default=0.0)


def measure(scene, sensors, grasp_tips, physics) -> dict[str, float | np.ndarray]:
    """This step's noise-free measurements: mean normal force, each grasp fingertip's normal force and summed tangential force
    (norm of the world vector sum) on the grasp's fingertips (N), object position in the hand frame and the world (m), object speed (m/s),
    any hand-prop contact, and the object mass (kg)."""
    data = physics.data.ptr
    b = scene.object_body_id
    force, rot = (v[grasp_tips] for v in sensors.exact(data))
    tangential = np.einsum("tij,tj->i", rot[:, :, :2], force[:, :2])  # world vector sum, as the controller's f_t
    return {"f_n": float(force[:, 2].mean()), "f_t": float(np.linalg.norm(tangential)), "tip_normals": force[:, 2].copy(),
            "pos_in_hand": scene.object_pose_in_hand(data)[0].copy(), "object_pos": data.xpos[b].copy(),
            "speed": float(np.linalg.norm(data.qvel[scene.object_dof_adr[:3]])),
            "contact": any(True for _ in hand_prop_contacts(scene, data)), "mass": float(physics.model.body_mass[b])}


def diverged(data) -> bool:
    """The state is not finite or moves absurdly fast: the solver lost the contacts."""
    return not (np.isfinite(data.qvel).all() and np.isfinite(data.efc_force[:data.nefc]).all() and np.abs(data.qvel).max() < 1e4)


def carried_phases(trajectory) -> set[str]:
    """Trajectory phases in which the hand carries the object (slip counts, no release is right)."""
    return {"lift", "transport", "hold", "let_go"} | {p for p in trajectory.phases if p.startswith("coin_")}

