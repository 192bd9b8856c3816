"""The python-control design predicts the co-simulated step response when the plant is linear.

Conventional drive without backlash or friction, semi-closed loop: the linear
two-mass model (harness/design.py) closed with the discrete PID must give the
overshoot, rise time and settling time that the FMU co-simulation shows
(python-control ``step_info`` on both).  The tolerance (15 %) covers what the
two-mass model leaves out: the worm axial float and pinion modes and the
quantised encoder.
"""
import control as ct
import numpy as np
import pytest

from harness.design import design
from harness.drives import make_config
from harness.loop import run_loop
from harness.master import Master
from harness.metrics import step_metrics

FRICTIONLESS = {"table.coulombTorque": 0.0, "table.staticTorque": 0.0,
                "worm.frictionCoefficient": 0.0, "worm.staticFrictionCoefficient": 0.0}


def test_linear_prediction_matches_cosimulated_step(plant_fmu):
    config = make_config("single-b0", "semi", overrides=FRICTIONLESS)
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
