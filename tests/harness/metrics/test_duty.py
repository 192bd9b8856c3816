"""harness.metrics.duty against closed forms: the RMS of a held square wave, the peak-to-peak of a sine."""
import math

import numpy as np
import pytest

from harness.metrics.duty import motor_duty, standstill_hunting


def test_rms_of_a_held_square_wave_and_the_ratios():
    t = np.arange(0, 1.0 + 1e-12, 1e-3)
    torque = np.where(t < 0.25, 12.0, -4.0)  # 12 N.m for a quarter, -4 N.m for the rest, each held per step
    duty = motor_duty(t, {"motorA": torque}, peak_rating=20.0, rms_rating=7.0)["motorA"]
    rms = math.sqrt(0.25 * 144.0 + 0.75 * 16.0)  # = sqrt(48)
    assert duty["peak_Nm"] == 12.0
    assert duty["rms_Nm"] == pytest.approx(rms, rel=1e-12)
    assert duty["peak_ratio"] == pytest.approx(0.6) and duty["rms_ratio"] == pytest.approx(rms / 7.0)


def test_standstill_hunting_is_the_peak_to_peak_over_each_dwell_window():
    t = np.arange(0, 2.0, 1e-4)
    angle = np.where(t < 1.0, 0.3 * np.sin(2 * math.pi * 50 * t), 0.0)  # hunting 0.6 p-p, then still
    out = standstill_hunting(t, angle, [0.9, 1.9], window=0.1)
    assert out["per_dwell"][0] == pytest.approx(0.6, rel=1e-3)
    assert out["per_dwell"][1] == 0.0
    assert out["max"] == out["per_dwell"][0]
