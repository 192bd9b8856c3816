"""The controller FMU's standard-library controller (fmu_src/double_worm_drive/controller.py).

Its PID and cascade are checked against python-control in tests/harness/servo/test_controllers.py;
here the torque laws against their formulas (harness/servo/laws.py's docstrings, written out
independently below) and the built-in references.
"""
import math

import numpy as np
import pytest

from double_worm_drive.controller import PID, Law, direction_of, quantize, reference

DT = 1e-3
RNG = np.random.default_rng(11)
VREF = np.sin(np.arange(600) * 0.03) * 0.05


def test_laws_follow_their_formulas():
    n, hold, drag = 240.0, 2.5, 3.1
    sync_gains = (5.0, 50.0, 0.01, 1e-3)
    law = Law(3, hold, drag, sync=PID(*sync_gains, DT, 20.0), total_ratio=n)
    reference_pid = PID(*sync_gains, DT, 20.0)
    bias, split = Law(2, bias=3.0, fade=8.0), Law(1, 1.5, 0.7)
    angles = zip(np.cumsum(RNG.standard_normal(300)) * 1e-3, np.cumsum(RNG.standard_normal(300)) * 1e-3)
    for k, (a, b) in enumerate(angles):
        u, d = 10 * math.sin(k * 0.05), direction_of(VREF[k], 0.0)
        # synchronised pair: u/2 + d drag on both, +-(D + hold), D the PID of -(qA - qB)/N
        rel = (quantize(a, 2 ** 20) - quantize(b, 2 ** 20)) / n
        diff = reference_pid.update(-rel)
        assert law.update(u, d, a, b) == (0.5 * u + d * drag + diff + hold, 0.5 * u + d * drag - diff - hold)
        tb = 3.0 * max(0.0, 1.0 - abs(u) / 8.0)  # fading electrical bias
        assert bias.update(u, d, 0, 0) == pytest.approx((0.5 * u + tb, 0.5 * u - tb), rel=1e-15, abs=1e-15)
        expected = (max(u, 0.0) + 1.5 + d * 0.7, min(u, 0.0) - 1.5 + d * 0.7)  # direction split
        assert split.update(u, d, 0, 0) == pytest.approx(expected, rel=1e-15, abs=1e-15)


def test_built_in_references():
    assert reference(0, 1.0, 0.2, 0.3, 1.0, 1.0, 0.0) == (0.2, 0.3)
    ang, spd = reference(1, 0.125, 0, 0, 2.0, 2.0, 0.0)  # quarter period of a 2 Hz sine
    assert ang == pytest.approx(2.0) and spd == pytest.approx(0.0, abs=1e-12)
    assert reference(2, 0.5, 0, 0, 1.5, 0, 1.0) == (0.0, 0.0) and reference(2, 1.0, 0, 0, 1.5, 0, 1.0) == (1.5, 0.0)
