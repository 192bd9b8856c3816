"""The inverse model (double_worm_drive.control.feedforward) against closed forms it does not use.

* Driving through a worm costs a P / eta_WG with the inclined-plane efficiency
  eta_WG = (cos a_n - mu tan l) / (cos a_n + mu cot l) (elements.worm_efficiencies, after the worm
  gear literature: engineering references, "Worm gear mechanics"); the model leaves out the thread
  friction's sin(l) component on the wheel, so it agrees to 0.5 % (documented in the module).
* Braking a load through a self-locking worm (mesh force against the motion) needs torque *in* the
  direction of motion: tan(l) < mu / cos(a_n) makes a P_c + mu' r_w |P_c| positive for P_c < 0.
* At rest the two motors hold the preload: +-a P0, with P0 the assembled plant's worm-mesh force.
* The chains share the table torque equally while both stay on their flanks, and the total matches
  J_load alpha + bearing friction.
"""
from __future__ import annotations

import math

import pytest

from double_worm_drive.control.feedforward import for_plant, mesh_forces, motor_torques, table_torque
from double_worm_drive.elements import self_locking, worm_efficiencies
from double_worm_drive.model import DriveModel
from double_worm_drive.parameters import DEG


def _drive(mode: int, **extra):
    model = DriveModel({"drive.mode": mode, **extra})
    return model, for_plant(model.constants, model.outputs()["wormA.force"])


def test_driving_costs_the_ideal_torque_over_the_forward_efficiency():
    model, ff = _drive(0, **{"table.coulombTorque": 0.0, "table.staticTorque": 0.0, "table.viscousDamping": 0.0})
    p = model.params
    eta_wg, _ = worm_efficiencies(p["worm.leadAngle"], p["worm.frictionCoefficient"], p["worm.normalPressureAngle"])
    speed = 0.05  # rad/s at the table: sliding far above the Stribeck velocity
    table = 300.0  # N.m a constant load would need; put it on the table as inertia x acceleration
    accel = table / ff.load_inertia
    t_a, t_b = motor_torques(ff, speed, accel)
    ideal = table / ff.total_ratio  # N.m at the motor, lossless
    inertia = ff.motor_inertia * ff.total_ratio * accel
    assert t_b == 0.0
    assert (t_a - inertia) == pytest.approx(ideal / eta_wg, rel=5e-3)
    assert (t_a - inertia) / ideal > 2.0  # the self-locking worm's 1/eta ~ 2.2 (engineering references)


def test_braking_through_a_self_locking_worm_needs_forward_torque():
    model, ff = _drive(0)
    p = model.params
    assert self_locking(p["worm.leadAngle"], p["worm.frictionCoefficient"], p["worm.normalPressureAngle"])
    speed = 0.05
    accel = -2000.0 / ff.load_inertia  # decelerate hard: the table pushes the worm (back-driving)
    t_a, _ = motor_torques(ff, speed, accel)
    inertia = ff.motor_inertia * ff.total_ratio * accel
    assert t_a - inertia > 0.0
    # and a worm that does not self-lock (lead 30 deg) brakes with backward torque, as J alpha says
    model, ff = _drive(0, **{"worm.leadAngle": 30 * DEG})
    t_a, _ = motor_torques(ff, speed, accel)
    assert t_a - ff.motor_inertia * ff.total_ratio * accel < 0.0


def test_at_rest_the_motors_hold_the_preload():
    model, ff = _drive(1)
    p0 = model.outputs()["wormA.force"]
    assert p0 > 1000.0
    t_a, t_b = motor_torques(ff, 0.0, 0.0)
    assert t_a == pytest.approx(ff.lead * p0, rel=1e-12)
    assert t_b == pytest.approx(-ff.lead * p0, rel=1e-12)


def test_chains_share_the_table_torque_and_one_lifts_off_beyond_the_preload():
    _, ff = _drive(1)
    torque = table_torque(ff, 0.02, 3.0)
    assert torque == pytest.approx(ff.load_inertia * 3.0 + ff.bearing_coulomb + ff.bearing_viscous * 0.02, rel=1e-3)
    p_a, p_b = mesh_forces(ff, torque)
    na = ff.total_ratio * ff.lead
    assert (p_a + p_b) * na == pytest.approx(torque, rel=1e-12)
    assert p_a - ff.preload_force == pytest.approx(p_b + ff.preload_force, rel=1e-12)
    big = 4.0 * ff.preload_force * na  # above the preload: chain B leaves its flank
    p_a, p_b = mesh_forces(ff, big)
    assert p_b == 0.0 and p_a * na == pytest.approx(big, rel=1e-12)


def test_friction_fades_through_zero_speed_without_a_step():
    _, ff = _drive(1)
    v = ff.stribeck_velocity / (ff.sliding_ratio * ff.total_ratio)  # table speed of the worm's Stribeck velocity
    values = [motor_torques(ff, s * v, 0.0)[0] for s in (-1e-6, 0.0, 1e-6)]
    assert max(values) - min(values) < 1e-4 * abs(values[1])
    assert motor_torques(ff, 2 * v, 0.0)[0] > motor_torques(ff, 0.5 * v, 0.0)[0] > values[1]
    assert math.isfinite(motor_torques(ff, 1e3, 1e3)[0])
