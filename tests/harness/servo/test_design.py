"""The python-control design predicts the co-simulated step response when the plant is linear.

Conventional drive without backlash or friction, semi-closed loop: the linear
two-mass model (harness/servo/design.py) closed with the discrete PID must give the
overshoot, rise time and settling time that the FMU co-simulation shows
(python-control ``step_info`` on both).  The tolerance (15 %) covers what the
two-mass model leaves out: the worm axial float and pinion modes and the
quantised encoder.
"""
import control as ct
import numpy as np
import pytest

from harness.servo.design import design
from harness.servo.drives import make_config
from harness.servo.loop import run_loop
from harness.cosim.master import Master
from harness.metrics.tracking import step_metrics

FRICTIONLESS = {"table.coulombTorque": 0.0, "table.staticTorque": 0.0,
                "worm.frictionCoefficient": 0.0, "worm.staticFrictionCoefficient": 0.0}


def test_linear_prediction_matches_cosimulated_step(plant_fmu):
    config = make_config("single-b0", "semi", overrides=FRICTIONLESS, controller="pid")
    d = design(config.plant, "semi")
    loop = ct.c2d(config.gains.transfer_function(), 1e-3, "tustin") * ct.c2d(d["model"].plant("semi"), 1e-3, "zoh")
    t = np.arange(0, 0.5, 1e-3)
    linear = step_metrics(t, ct.step_response(ct.feedback(loop, 1), T=t).outputs, 1.0)
    target = 1e-4  # rad: small enough that the torque stays far from its limit
    with Master(plant_fmu) as master:
        rec = run_loop(master, config, lambda time: (target, 0.0), 0.5)
    cosim = step_metrics(rec["time"], rec["measured"] / target, 1.0)
    for key in ("overshoot_percent", "rise_time_s", "settling_time_s"):
        assert cosim[key] == pytest.approx(linear[key], rel=0.15), key
    assert d["margins"]["phase_margin_deg"] >= 45 and d["margins"]["gain_margin_dB"] >= 6


@pytest.mark.parametrize("drive", ["single-b0", "double"])
def test_cascade_linear_prediction_matches_cosimulated_step_fully_closed(plant_fmu, drive):
    """P-PI cascade, table encoder: the python-control closed loop against the frictionless FMU.

    Settling is allowed 20 % (overshoot and rise time 15 %): for the double drive the two-mass
    model leaves out the differential mode of the two motors, which the synchronised-pair loop
    holds at 200 rad/s, and the settling time is a threshold crossing that small tail
    differences move.
    """
    from harness.servo.design import cascade_closed_loop, design_cascade

    config = make_config(drive, "full", overrides=FRICTIONLESS, controller="cascade")
    d = design_cascade(config.plant, "full")
    t = np.arange(0, 0.3, 1e-3)
    closed = cascade_closed_loop(d["model"], config.cascade, 1e-3, "full")
    linear = step_metrics(t, ct.step_response(closed, T=t).outputs[1, 0], 1.0)
    target = 1e-4
    with Master(plant_fmu) as master:
        rec = run_loop(master, config, lambda time: (target, 0.0), 0.3)
    cosim = step_metrics(rec["time"], rec["table.angle"] / target, 1.0)
    for key in ("overshoot_percent", "rise_time_s", "settling_time_s"):
        rel = 0.2 if key == "settling_time_s" else 0.15
        assert cosim[key] == pytest.approx(linear[key], rel=rel, abs=2e-3 if key != "overshoot_percent" else 2.0), key
    for m in (d["margins"], d["velocity_margins"]):
        assert m["phase_margin_deg"] >= 45 and m["gain_margin_dB"] >= 6
