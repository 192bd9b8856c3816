"""Tracking metrics on synthetic signals with known answers (harness/metrics/tracking.py)."""
import math

import numpy as np
import pytest

from harness.metrics.tracking import limit_cycle, reversal_metrics, reversal_times, step_metrics


def test_reversal_times_of_a_sine_velocity():
    t = np.arange(0, 2.0, 1e-3)
    v = np.cos(2 * math.pi * t)  # reversals of position at t = 0.25, 0.75, 1.25, 1.75
    np.testing.assert_allclose(reversal_times(t, v), [0.25, 0.75, 1.25, 1.75], atol=1e-3)


def test_reversal_spike_and_delay_of_a_delayed_follower():
    """actual(t) = reference(t - d), reference sin(w t): the follower turns d after the reference and
    then needs tau = arccos(1 - threshold) / w to move ``threshold`` back from its peak."""
    t = np.arange(0, 2.0, 1e-5)
    d, w, thr = 0.02, 2 * math.pi, 1e-3
    ref = np.sin(w * t)
    act = np.sin(w * (t - d))
    m = reversal_metrics(t, ref, act, w * np.cos(w * t), window=0.1, threshold=thr)
    expected = d + math.acos(1 - thr) / w
    np.testing.assert_allclose(m["delays_s"], expected, atol=2e-5)
    # max |sin(x) - sin(x - w d)| over the window: bounded by w d
    assert 0 < m["spike_max"] <= w * d
    assert m["rms_error"] == pytest.approx(np.sqrt(np.mean((ref - act) ** 2)))


def test_limit_cycle_amplitude_and_period():
    t = np.arange(0, 1.0, 1e-4)
    lc = limit_cycle(t, 3.0 + 0.5 * np.sin(2 * math.pi * 7 * t))
    assert lc["oscillating"] and lc["amplitude"] == pytest.approx(0.5, rel=1e-3)
    assert lc["period_s"] == pytest.approx(1 / 7, rel=1e-3)
    assert not limit_cycle(t, np.full_like(t, 2.0))["oscillating"]


def test_step_metrics_of_a_second_order_response():
    """Underdamped zeta = 0.3: overshoot exp(-pi zeta / sqrt(1 - zeta^2)) = 37.2 %."""
    zeta, wn = 0.3, 10.0
    t = np.arange(0, 5, 1e-3)
    wd = wn * math.sqrt(1 - zeta ** 2)
    y = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta ** 2) * np.sin(wd * t))
    m = step_metrics(t, y, 1.0)
    assert m["overshoot_percent"] == pytest.approx(100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta ** 2)),
                                                   rel=1e-3)


def test_step_metrics_of_a_response_that_never_reaches_90_percent():
    """A stuck or slow axis (first order, tau = 1 s, observed 1 s: 63 %) has no rise or settling time."""
    t = np.linspace(0.0, 1.0, 1001)
    m = step_metrics(t, 1 - np.exp(-t), 1.0)
    assert np.isnan(m["rise_time_s"]) and np.isnan(m["settling_time_s"]) and m["overshoot_percent"] == 0.0
