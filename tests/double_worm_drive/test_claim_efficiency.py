"""Worm efficiency in steady sliding follows the inclined-plane formulas.

the inclined-plane formulas of worm gearing (Shigley's Mechanical Engineering Design; Niemann & Winter, Maschinenelemente III), with alpha_n:
  eta_WG = (cos a_n - mu tan l) / (cos a_n + mu cot l)   worm drives wheel
  eta_GW = (cos a_n - mu cot l) / (cos a_n + mu tan l)   wheel drives worm
Forward: a constant motor torque drives the table against viscous drag.
Backward: a constant table torque drives the motor against its viscous loss.
The gear mesh is lossless in steady state (constant stiffness, no STE), and
the sliding speed is over ten times the Stribeck velocity (exp(-100) of the
static excess remains), so the measured power ratio must equal the formula.
"""
import math

import pytest

from tests.double_worm_drive.runs import SMOOTH_MESH, run
from double_worm_drive.model import DriveModel

BASE = {**SMOOTH_MESH, "drive.mode": 0, "table.coulombTorque": 0.0, "table.staticTorque": 0.0}


def eta_forward(lam, mu, alpha_n):
    return (math.cos(alpha_n) - mu * math.tan(lam)) / (math.cos(alpha_n) + mu / math.tan(lam))


def eta_backward(lam, mu, alpha_n):
    return (math.cos(alpha_n) - mu / math.tan(lam)) / (math.cos(alpha_n) + mu * math.tan(lam))


@pytest.mark.parametrize("lam_deg, mu", [(3.0, 0.06), (10.0, 0.03), (20.0, 0.1)])
def test_forward_efficiency(lam_deg, mu):
    lam = math.radians(lam_deg)
    model = DriveModel({**BASE, "worm.leadAngle": lam, "worm.frictionCoefficient": mu,
                        "worm.staticFrictionCoefficient": mu, "table.viscousDamping": 2000.0})
    torque = 2.0
    _, rec = run(model, 0.8, 1e-3, lambda t: (torque, 0.0, 0.0), ["motorA.speed", "table.speed"])
    w_m, w_t = rec["motorA.speed"][-1], rec["table.speed"][-1]
    assert w_m * model.constants.r_w / math.cos(lam) > 10 * model.params["worm.stribeckVelocity"]
    eta = 2000.0 * w_t ** 2 / (torque * w_m)
    assert eta == pytest.approx(eta_forward(lam, mu, math.radians(20)), rel=1e-4)


@pytest.mark.parametrize("lam_deg, mu", [(15.0, 0.06), (25.0, 0.1)])
def test_back_drive_efficiency(lam_deg, mu):
    lam = math.radians(lam_deg)
    assert eta_backward(lam, mu, math.radians(20)) > 0  # not self-locking
    model = DriveModel({**BASE, "worm.leadAngle": lam, "worm.frictionCoefficient": mu,
                        "worm.staticFrictionCoefficient": mu, "table.viscousDamping": 0.0,
                        "motor.viscousDamping": 0.05})
    load = 1500.0
    _, rec = run(model, 1.0, 1e-3, lambda t: (0.0, 0.0, load), ["motorA.speed", "table.speed"])
    w_m, w_t = rec["motorA.speed"][-1], rec["table.speed"][-1]
    assert abs(w_m) * model.constants.r_w / math.cos(lam) > 10 * model.params["worm.stribeckVelocity"]
    eta = 0.05 * w_m ** 2 / (load * w_t)
    assert eta == pytest.approx(eta_backward(lam, mu, math.radians(20)), rel=1e-4)
