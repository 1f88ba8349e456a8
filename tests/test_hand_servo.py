"""The hand's finger servos (conf/hand/shadow.yaml `actuator`) track a step command without oscillating."""

from pathlib import Path

import hydra
import mujoco
import numpy as np
import pytest
from omegaconf import OmegaConf

from tensorsyn.hands.mjcf import hand_model

CONF = Path(__file__).resolve().parents[1] / "conf"


@pytest.fixture(scope="module")
def hand():
    return hydra.utils.instantiate(OmegaConf.load(CONF / "hand/shadow.yaml"))


def test_actuator_field_sets_every_servo(hand):
    model = hand_model(hand)
    kp, limit = hand.actuator["kp"], hand.actuator["force_range"]
    assert np.allclose(model.actuator_gainprm[:, 0], kp) and np.allclose(model.actuator_biasprm[:, 1], -kp)
    assert np.allclose(model.actuator_forcerange, [-limit, limit]) and hand.actuator["source"]


def test_finger_servo_tracks_a_step_without_oscillation(hand):
    """Each actuated joint, from 0, commanded 40% of the way to its farther limit on its own (hand in the air, no contacts,
    2 ms steps):
    it stays within 5% of the step after 0.3 s, overshoots less than 15%, swings across the target
    at most twice (by more than 1%) and is still after 0.5 s."""
    model = hand_model(hand)
    dt, steps = 0.002, 500
    opt_dt, flags = model.opt.timestep, model.opt.disableflags
    model.opt.timestep = dt
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT  # a finger blocked by its neighbour is not the servo
    settling, overshoot = [], []
    try:
        for a in range(model.nu):
            joint = model.actuator_trnid[a, 0]
            lo, hi = model.actuator_ctrlrange[a]
            start = float(np.clip(0.0, lo, hi))
            target = start + 0.4 * ((hi if hi - start >= start - lo else lo) - start)
            data = mujoco.MjData(model)
            data.qpos[model.jnt_qposadr[joint]] = start
            data.ctrl[:] = np.clip(0.0, model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1])
            data.ctrl[a] = target
            q = np.empty(steps)
            for i in range(steps):
                mujoco.mj_step(model, data)
                q[i] = data.qpos[model.jnt_qposadr[joint]]
            step = target - start
            err = (q - target) / step
            name = model.actuator(a).name
            assert err.max() < 0.15, f"{name}: overshoot {err.max():.3f} of the step"
            outside = np.nonzero(np.abs(err) > 0.05)[0]
            settle = (outside[-1] + 1) * dt if len(outside) else 0.0
            assert settle < 0.3, f"{name}: settles (last exit from the 5% band) at {settle:.3f} s"
            big = err[np.abs(err) > 0.01]  # swings past the target by more than 1% of the step
            crossings = np.count_nonzero(np.diff(np.sign(big)) != 0)
            assert crossings <= 2, f"{name}: swings across its target {crossings} times (oscillates)"
            assert np.abs(err[steps // 2:]).max() < 0.01, f"{name}: still moving after {steps // 2 * dt} s"
            settling.append(settle)
            overshoot.append(max(err.max(), 0.0))
    finally:
        model.opt.timestep, model.opt.disableflags = opt_dt, flags
    print(f"servo step at kp {hand.actuator['kp']}: overshoot max {max(overshoot):.3f}, settling max {max(settling):.3f} s")
