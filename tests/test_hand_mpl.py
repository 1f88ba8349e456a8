"""The MPL hand (conf/hand/mpl.yaml): a published MJCF (the `dexterity` wheel's mpl_right.xml) taken
as it ships, with tendon and equality couplings, unnamed mesh collision geoms and no fingertip sites."""

from __future__ import annotations

import copy

import mujoco
import numpy as np
import pytest
import torch
from hydra.utils import instantiate
from omegaconf import OmegaConf

from tensorsyn.hands import hand_model
from tensorsyn.hands.mjcf import joint_limits
from tests.conftest import CONF
from tests.test_hands import _fk_matches_mujoco, _points_on_their_geoms, couplings_follow_in_physics


@pytest.fixture(scope="module")
def mpl():
    with pytest.warns(UserWarning, match="apirate"):  # the MJCF is loaded unedited: MuJoCo 4 rejects apirate
        hand = instantiate(OmegaConf.load(CONF / "hand" / "mpl.yaml"))
        hand_model(hand)
    return hand


def test_mpl_fk_and_points_on_the_fitted_geoms(mpl):
    model = hand_model(mpl)
    assert (model.njnt, model.nu) == (22, 13) and len(mpl.grasp_type_names) == 8
    _fk_matches_mujoco(mpl)
    _points_on_their_geoms(mpl)
    for point in mpl.contact_points.values():  # contact points sit on fitted capsules, not on meshes
        g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, point.geom)
        assert model.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE, point.name


def test_mpl_coupled_config_satisfies_the_mjcf_constraints(mpl):
    """`coupled` reproduces the MJCF's own couplings: every tendon equality (sum of coef x joint = 0)
    and joint equality (joint1 = polycoef(joint2)) holds for postures the config couples."""
    model = hand_model(mpl)
    lim = joint_limits(mpl).double()
    g = torch.Generator().manual_seed(0)
    q = lim[:, 0] + torch.rand(64, mpl.n_joints, generator=g, dtype=torch.float64) * (lim[:, 1] - lim[:, 0])
    for name, c in mpl.coupled.items():  # drivers where no coupled joint reaches its limit
        lo, hi = (float(x) for x in lim[mpl.joint_index(name)])
        top = min(float(lim[mpl.joint_index(c["driver"]), 1]), hi / c["ratio"])
        col = q[:, mpl.joint_index(c["driver"])]
        q[:, mpl.joint_index(c["driver"])] = col.clamp(max(0.0, lo / c["ratio"]), top)
    q = mpl.apply_coupling(q).numpy()
    index = {n: k for k, n in enumerate(mpl.joints)}
    checked = 0
    for e in range(model.neq):
        if model.eq_type[e] == mujoco.mjtEq.mjEQ_TENDON:
            t = model.eq_obj1id[e]
            adr, num = model.tendon_adr[t], model.tendon_num[t]
            joints = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, model.wrap_objid[w]) for w in range(adr, adr + num)]
            length = sum(model.wrap_prm[w] * q[:, index[j]] for w, j in zip(range(adr, adr + num), joints))
            np.testing.assert_allclose(length, 0.0, atol=1e-5)  # m; a 1% ratio error gives ~1e-4
        elif model.eq_type[e] == mujoco.mjtEq.mjEQ_JOINT:
            j1, j2 = (mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, i) for i in (model.eq_obj1id[e], model.eq_obj2id[e]))
            poly = model.eq_data[e, :5]
            np.testing.assert_allclose(q[:, index[j1]], np.polyval(poly[::-1], q[:, index[j2]]), atol=1e-3)
        checked += 1
    assert checked == model.neq == 9  # 8 tendon couplings (PIP, DIP of four fingers) + ring/little abduction


def test_mpl_coupled_joints_follow_their_drivers_in_physics(mpl):
    """The equality constraints move the coupled joints and the kp 5 servos reach their targets
    (self-contacts off: the ring and little knuckles touch at rest and push the little finger out)."""
    model = copy.deepcopy(hand_model(mpl))
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    couplings_follow_in_physics(mpl, model, tolerance=0.03)


@pytest.mark.slow
def test_mpl_datagen_smoke(mpl, thesis_objects, grasp_physics):
    """A few palmar pinches of the large cylinder synthesized and held in physics."""
    from tensorsyn.data import schema
    from tensorsyn.data.synthesizer import SynthesisConfig, synthesize

    cfg = SynthesisConfig(grasps_per_cell=1, habits=4, grasp_types=["palmar_pinch"], objects=["cylinder_large"])
    td, report = synthesize(mpl, thesis_objects, grasp_physics, cfg, seed=0, progress=False)
    assert report.n_verified >= 1, report
    assert td[schema.POSTURE].shape[1] == 22
    assert set(schema.decode(td[schema.GRASP_TYPE], mpl.grasp_type_names)) == {"palmar_pinch"}
