"""Item 7: a self-locking worm holds a steady table load without creep; a non-locking one back-drives.

Self-locking (the inclined plane with the normal pressure angle, Shigley's Mechanical Engineering Design): tan(lambda) <= mu / cos(alpha_n).
Defaults: lambda = 3 deg, mu_s = 0.08, alpha_n = 20 deg -> tan 3 deg = 0.0524 <= 0.0851.
With lambda = 15 deg, tan = 0.268 > 0.0851: the load back-drives the motors.
The motors are unpowered (zero torque); the load is applied by a smooth
0.05 s ramp, the transient settles for 0.2 s, then the motor angles must not
move by more than 1e-9 rad over the next 1 s.
"""
import math

import numpy as np
import pytest

from tests.double_worm_drive.runs import run
from double_worm_drive.model import DriveModel

LOAD = 300.0  # N.m on the table, below any breakaway of a self-locking worm


def smooth_load(t, ramp=0.05):
    return LOAD * (0.5 - 0.5 * math.cos(math.pi * min(t / ramp, 1.0)))


def motor_angles(params):
    model = DriveModel(params)
    names = ["motorA.angle", "motorB.angle", "table.angle"]
    t, rec = run(model, 1.2, 1e-3, lambda t: (0.0, 0.0, smooth_load(t)), names)
    return t, rec


@pytest.mark.parametrize("mode", [0, 1])
def test_self_locking_worm_holds_without_creep(mode):
    # The conventional drive starts inside its gear-mesh gap; the claim is the static self-locking of
    # the worm, so it runs without the gap (a load that first crosses the gap rattles the chain).
    params = {"drive.mode": mode, **({"mesh.backlash": 0.0} if mode == 0 else {})}
    lam, mu_s, alpha = math.radians(3), 0.08, math.radians(20)
    assert math.tan(lam) <= mu_s / math.cos(alpha)  # the documented defaults self-lock
    t, rec = motor_angles(params)
    i0 = int(np.searchsorted(t, 0.2))
    for name in ("motorA.angle", "motorB.angle"):
        drift = np.max(np.abs(rec[name][i0:] - rec[name][i0]))
        assert drift < 1e-9, (name, drift)
    assert abs(rec["table.angle"][-1]) > 0  # the load did deflect the drive elastically


@pytest.mark.parametrize("mode", [0, 1])
def test_non_locking_worm_is_back_driven(mode):
    params = {"drive.mode": mode, "worm.leadAngle": math.radians(15)}
    assert math.tan(math.radians(15)) > 0.08 / math.cos(math.radians(20))
    t, rec = motor_angles(params)
    assert abs(rec["motorA.angle"][-1] - rec["motorA.angle"][int(np.searchsorted(t, 0.2))]) > 1e-2
