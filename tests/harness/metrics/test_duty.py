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


def _masks(t, read_times, window):
    """The windows as the whole-record boolean masks (the definition :func:`window_samples` must meet)."""
    return [(t > tr - window - 1e-9) & (t <= tr + 1e-9) for tr in read_times]


@pytest.mark.parametrize("step", [1e-3, 125e-6])
def test_window_samples_select_what_the_masks_select(step):
    from harness.metrics.duty import window_samples

    t = np.arange(20001) * step  # a record's time, k h
    # windows inside, at the ends, beyond the record, ending exactly on a sample, of zero and negative length
    read_times = [0.0, 5 * step, t[-1], t[-1] + 1.0, -1.0, 0.5, 100 * step, 1234 * step + 0.3e-9]
    for window in (0.02, 0.0, 3 * step, -0.01):
        chosen = window_samples(t, read_times, window)
        for sel, mask in zip(chosen, _masks(t, read_times, window)):
            assert isinstance(sel, slice)
            assert np.array_equal(np.arange(len(t))[sel], np.nonzero(mask)[0])
    shuffled = t[::-1]
    for sel, mask in zip(window_samples(shuffled, read_times, 0.02), _masks(shuffled, read_times, 0.02)):
        assert np.array_equal(sel, mask)  # not increasing: the masks themselves


def test_standstill_hunting_equals_the_masked_peak_to_peak_bit_for_bit():
    rng = np.random.default_rng(230)
    t = np.arange(40001) * 125e-6
    angle = rng.standard_normal(len(t)).cumsum()
    read_times = sorted(rng.uniform(-0.5, 5.5, 40))
    out = standstill_hunting(t, angle, read_times, window=0.25)
    slow = [float(np.ptp(angle[m])) if np.any(m) else float("nan") for m in _masks(t, read_times, 0.25)]
    assert np.array_equal(out["per_dwell"], slow, equal_nan=True)
    assert out["max"] == float(np.nanmax(slow))
