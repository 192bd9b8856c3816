"""The industrial servo's python-control design (harness.servo.industrial_design) and what it predicts.

* The margins it reports hold: PM >= 45 deg at every gain crossover and GM >= 6 dB in both friction
  states, the gain margin taken from the closed-loop poles (the outer gain raised until a pole leaves
  the unit circle), and the position loop's step response does not overshoot by more than 1 %.
* The linear closed loop predicts the co-simulation: the frictionless, gapless FMU driven by the
  servo with its feed-forward switched off follows the python-control closed loop of the same
  realisation (the discrete plant, PI, filters, current lag and delay) fed with the recorded
  set point, to 5 % of the step.  The two differ by what the linearisation leaves out: the STE,
  the mesh-stiffness fluctuation and the encoder quantisation.
"""
from __future__ import annotations

import dataclasses

import control as ct
import numpy as np
import pytest

from harness.cosim.master import Master
from harness.servo.defaults import GM_MIN, PM_MIN
from harness.servo.drives import drive_plant, make_config
from harness.servo.industrial_design import MAX_OVERSHOOT, _Plant, _frequencies, cascade_closed_loop, design
from harness.servo.loop import run_loop

FRICTIONLESS = {"table.coulombTorque": 0.0, "table.staticTorque": 0.0,
                "worm.frictionCoefficient": 0.0, "worm.staticFrictionCoefficient": 0.0}


@pytest.fixture(scope="module", params=[("double", "semi"), ("single-b20", "full")], ids=lambda p: "-".join(p))
def designed(request):
    drive, loop = request.param
    return drive, loop, design(drive_plant(drive), loop)


def test_reported_margins_meet_the_rule_in_both_friction_states(designed):
    _, _, d = designed
    for loop_margins in (d["speed_margins"], d["position_margins"]):
        for state in ("stuck", "sliding"):
            m = loop_margins[state]
            pm = m["phase_margin_deg"]
            assert np.isnan(pm) or pm >= PM_MIN, (state, m)
            assert m["gain_margin_dB"] >= GM_MIN, (state, m)
    assert d["settings"].kv > 0 and d["settings"].speed_kp > 0


def test_position_step_does_not_overshoot(designed):
    drive, loop, d = designed
    s = d["settings"]
    dt = s.servo_clock
    plant = _Plant(drive_plant(drive), False, dt, "common", np.exp(1j * _frequencies(dt)[:2] * dt))
    closed = cascade_closed_loop(s, plant, s.kv, {"semi": 0, "full": 1}[loop])
    y = np.asarray(ct.step_response(closed, T=np.arange(0, max(0.5, 8.0 / s.kv), dt)).outputs).reshape(-1)
    assert y.max() <= 1.0 + MAX_OVERSHOOT
    assert y[-1] == pytest.approx(1.0, abs=0.02)


def test_linear_closed_loop_predicts_the_frictionless_cosimulation(plant_fmu):
    from harness.cosim.native_plant import build_native_plant

    config = make_config("double-b0", "semi", overrides=FRICTIONLESS)
    servo = dataclasses.replace(config.servo, feedforward=config.servo.feedforward.scaled(0.0),
                                speed_feedforward=0.0, standstill_window=0.0)
    config = dataclasses.replace(config, servo=servo)
    target = 2e-4  # rad: far from the torque limits
    stop = 0.3
    with Master(build_native_plant(plant_fmu.parent / "native-design")) as master:
        rec = run_loop(master, config, lambda t: (target, 0.0), stop)
    dt = servo.servo_clock
    plant = _Plant(config.plant, False, dt, "common", np.exp(1j * _frequencies(dt)[:2] * dt))
    closed = cascade_closed_loop(servo, plant, servo.kv, 0)
    linear = ct.forced_response(closed, T=rec["time"], U=rec["reference"]).outputs.reshape(-1)
    measured = rec["measured"]
    assert np.ptp(measured) > 0.9 * target
    assert np.max(np.abs(measured - linear)) <= 0.05 * target
