"""The industrial servo's specification (double_worm_drive.control.industrial): its pieces against closed forms.

* the fine interpolator is a cubic Hermite segment: fed exact samples of a cubic, it reproduces the
  cubic, its speed and acceleration one IPO period late (exact up to rounding);
* the quadrant-error injection fires at a sign change of the set-point speed, also after a dwell, and
  decays as exp(-t / T);
* the MD32450-style backlash offset ramps from -B/2 to +B/2 over its ramp time;
* per-motor limits give the relative-angle loop priority;
* out-of-range settings are refused with the setting named (issue: bad input).
"""
from __future__ import annotations

import dataclasses
import math

import pytest

from double_worm_drive.control.feedforward import FeedForward
from double_worm_drive.control.industrial import MAX_STANDSTILL_WINDOW, IndustrialServo, ServoSettings

DT = 125e-6


def test_fine_interpolation_reproduces_a_cubic_one_ipo_period_late():
    c = (0.01, 0.2, -0.5, 3.0)  # theta(t) = c0 + c1 t + c2 t^2 + c3 t^3 [rad]

    def theta(t):
        return c[0] + c[1] * t + c[2] * t * t + c[3] * t ** 3

    def speed(t):
        return c[1] + 2 * c[2] * t + 3 * c[3] * t * t

    def accel(t):
        return 2 * c[2] + 6 * c[3] * t

    s = ServoSettings(jerk_cycles=1, ipo_cycles=8, motors=1, kv=0.0, speed_kp=0.0)
    servo = IndustrialServo(s)
    period = s.ipo_cycles * DT
    for k in range(8 * 20):
        t = k * DT
        t_ipo = (k // 8) * period
        servo._ipo_sample(theta(t_ipo), speed(t_ipo)) if k % 8 == 0 else None
        if k >= 8:
            angle, v, a = servo._fine(k % 8)
            late = t - period
            assert angle == pytest.approx(theta(late), abs=1e-14)
            assert v == pytest.approx(speed(late), rel=1e-9, abs=1e-12)
            assert a == pytest.approx(accel(late), rel=1e-6, abs=1e-9)


def _run(servo, speeds, clocks_each):
    """Feed a C1 set point: the speed ramps linearly to each of ``speeds`` over ``clocks_each`` clocks, the
    angle is its exact integral (a trapezoidal profile, as the IPO gives)."""
    out = []
    for target in speeds:
        start = servo.ipo_speed
        for i in range(clocks_each):
            v0 = start + (target - start) * i / clocks_each
            v1 = start + (target - start) * (i + 1) / clocks_each
            out.append((servo.step(servo.ipo_angle, v0, 0.0, 0.0, 0.0), servo.qec, servo.backlash_offset))
            servo.ipo_angle += 0.5 * (v0 + v1) * DT
        servo.ipo_speed = target
    return out


def _servo(settings):
    servo = IndustrialServo(settings)
    servo.ipo_angle = 0.0
    servo.ipo_speed = 0.0
    return servo


def test_quadrant_injection_fires_at_each_reversal_also_after_a_dwell_and_decays():
    s = ServoSettings(motors=1, kv=0.0, speed_kp=0.0, jerk_cycles=1, qec_amplitude=0.01, qec_time=2e-3)
    servo = _servo(s)
    _run(servo, [0.1] * 3, 80)          # moving + from rest: no injection at the start
    assert servo.qec == 0.0
    _run(servo, [0.0] * 3, 80)          # to a dwell: the direction is remembered
    fired = [q for _, q, _ in _run(servo, [-0.1] * 3, 80) if q != 0.0]
    assert fired and fired[0] == pytest.approx(-0.01, rel=1e-12)
    assert fired[-1] == pytest.approx(-0.01 * math.exp(-(len(fired) - 1) * DT / 2e-3), rel=1e-9)


def test_backlash_offset_ramps_across_the_reversal_over_its_ramp_time():
    b = 1e-4
    ramp = 4e-3
    s = ServoSettings(motors=1, kv=0.0, speed_kp=0.0, jerk_cycles=1, backlash_compensation=b, backlash_ramp_time=ramp)
    servo = _servo(s)
    _run(servo, [0.1] * 2, 80)
    assert servo.backlash_offset == pytest.approx(0.5 * b)
    offsets = [o for _, _, o in _run(servo, [-0.1] * 2, 80)]
    moving = [o for o in offsets if abs(o) < 0.5 * b * (1 - 1e-9)]
    assert offsets[-1] == pytest.approx(-0.5 * b)
    assert len(moving) * DT == pytest.approx(ramp, abs=2 * DT)


def test_per_motor_limits_give_the_relative_loop_priority():
    ff = FeedForward(n_chains=2, lead=0.0015, preload_force=5000.0)  # holding torques +-7.5 N.m
    s = ServoSettings(motors=2, kv=0.0, speed_kp=1e4, speed_tn=0.0, torque_limit_a=10.0, torque_limit_b=10.0,
                      current_time=0.0,
                      jerk_cycles=1, feedforward=ff)
    servo = IndustrialServo(s)
    for _ in range(40):
        ta, tb = servo.step(0.0, 1.0, 0.0, 0.0, 0.0)  # a large speed error: the common demand saturates
    assert servo.saturated
    assert ta == pytest.approx(10.0)
    assert tb - (-7.5) == pytest.approx(10.0 - 7.5)  # the common part is what A's headroom leaves
    assert ta - tb == pytest.approx(15.0)            # the preload hold is kept whole


def test_electrical_tension_pulls_the_motors_against_each_other_by_twice_its_torque():
    s = ServoSettings(motors=2, kv=0.0, speed_kp=0.0, speed_tn=0.0, current_time=0.0, jerk_cycles=1,
                      tension_torque=3.0)
    servo = IndustrialServo(s)
    plain = IndustrialServo(dataclasses.replace(s, tension_torque=0.0))
    for _ in range(20):
        ta, tb = servo.step(0.0, 0.0, 0.0, 0.0, 0.0)
        pa, pb = plain.step(0.0, 0.0, 0.0, 0.0, 0.0)
    assert (ta - pa, tb - pb) == (3.0, -3.0)  # at rest, no feed-forward: the tension alone
    single = IndustrialServo(dataclasses.replace(s, motors=1))
    assert single.step(0.0, 0.0, 0.0, 0.0, 0.0) == (0.0, 0.0)  # one motor: nothing to pull against


def test_each_motor_has_its_own_limit_and_the_tighter_headroom_sets_the_common_part():
    # holding torques +-2 N.m; A may give 10 N.m, B only 4 N.m: the common part is min(10 - 2, 4 + 2) = 6
    ff = FeedForward(n_chains=2, lead=0.0015, preload_force=2.0 / 0.0015)
    s = ServoSettings(motors=2, kv=0.0, speed_kp=1e4, speed_tn=0.0, torque_limit_a=10.0, torque_limit_b=4.0,
                      current_time=0.0, jerk_cycles=1, feedforward=ff)
    servo = IndustrialServo(s)
    for _ in range(40):
        ta, tb = servo.step(0.0, 1.0, 0.0, 0.0, 0.0)
    assert servo.saturated
    assert tb == pytest.approx(4.0)   # B at its own limit
    assert ta == pytest.approx(8.0)   # A below its limit by what B could not take
    assert ta - tb == pytest.approx(4.0)  # the hold is kept whole


@pytest.mark.parametrize("change, name", [
    ({"servo_clock": 0.0}, "servo_clock"), ({"servo_clock": -1e-4}, "servo_clock"),
    ({"servo_clock": 1e-3}, "servo_clock"), ({"ipo_cycles": 2.5}, "ipo_cycles"), ({"ipo_cycles": 0}, "ipo_cycles"),
    ({"lowpass_frequency": 4000.0}, "lowpass_frequency"), ({"lowpass_damping": -0.1}, "lowpass_damping"),
    ({"notch1_frequency": 5000.0}, "notch1_frequency"), ({"torque_limit_a": 0.0}, "torque_limit_a"),
    ({"torque_limit_b": -5.0}, "torque_limit_b"), ({"standstill_window": 2 * MAX_STANDSTILL_WINDOW}, "standstill_window"),
    ({"kv": math.inf}, "kv"), ({"speed_kp": math.nan}, "speed_kp"), ({"speed_kp": -1.0}, "speed_kp"),
])
def test_out_of_range_settings_are_refused_with_their_name(change, name):
    with pytest.raises(ValueError, match=name):
        IndustrialServo(dataclasses.replace(ServoSettings(), **change))


def test_allowed_clocks_span_62_5_to_500_us():
    for clock in (62.5e-6, 125e-6, 250e-6, 500e-6):
        IndustrialServo(ServoSettings(servo_clock=clock))
