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
    m = reversal_metrics(t, ref, act, w * np.cos(w * t), band=1e-6, threshold=thr)
    expected = d + math.acos(1 - thr) / w
    np.testing.assert_allclose(m["delays_s"], expected, atol=2e-5)
    # max |sin(x) - sin(x - w d)| over the window: bounded by w d
    assert 0 < m["spike_max"] <= w * d
    assert m["rms_error"] == pytest.approx(np.sqrt(np.mean((ref - act) ** 2)))


def test_reversal_spike_peaking_after_100_ms_is_measured_whole():
    """A lost-motion error pulse that peaks 0.15 s after each reversal and decays back into the band.

    err(t) = P (t - t_r)/tau exp(1 - (t - t_r)/tau) peaks at t_r + tau with value P (a known
    closed form); a fixed 0.1 s window would report P (0.1/tau) exp(1 - 0.1/tau) = 0.855 P.
    """
    t = np.arange(0, 4.45, 1e-4)
    v_ref = np.cos(2 * math.pi * 0.5 * t)  # reversals at t = 0.5, 1.5, 2.5, 3.5 s
    tau, peak, band = 0.15, 95.1, 5.0
    err = np.zeros_like(t)
    for tr in (0.5, 1.5, 2.5, 3.5):
        s = np.clip(t - tr, 0.0, None)
        err += np.where(t >= tr, peak * (s / tau) * np.exp(1 - s / tau), 0.0) * (t < tr + 0.99)
    ref = np.sin(math.pi * t)
    m = reversal_metrics(t, ref, ref - err, v_ref, band=band)
    np.testing.assert_allclose(m["reversal_times_s"], [0.5, 1.5, 2.5, 3.5], atol=2e-4)
    np.testing.assert_allclose(m["spikes"], peak, rtol=1e-6)
    # each window ends where the decaying pulse re-enters the band: P x e^(1-x) = band, x = s / tau > 1
    from scipy.optimize import brentq
    x_back = brentq(lambda x: peak * x * math.exp(1 - x) - band, 1.0, 50.0)
    np.testing.assert_allclose(m["windows_s"], x_back * tau, atol=2e-4)
    assert all(w > 0.1 for w in m["windows_s"]) and m["band"] == band


def test_reversal_window_stops_at_the_next_reversal_when_the_error_stays_out_of_band():
    t = np.arange(0, 2.0, 1e-3)
    v_ref = np.cos(2 * math.pi * t)  # reversals at 0.25, 0.75, 1.25, 1.75
    err = 5.0 + 0.0 * t  # never back in the band
    err[t > 0.7] = 7.0
    m = reversal_metrics(t, np.zeros_like(t), -err, v_ref, band=1.0)
    assert m["spikes"][0] == 7.0  # the larger error before the second reversal is part of the first window
    np.testing.assert_allclose(m["windows_s"][:3], 0.499, atol=2e-3)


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


def test_peak_times_follow_the_metric_window_not_the_largest_error_overall():
    """A window of 0 (error never left the band) runs to the next reversal; a later, larger error outside
    the second reversal's window is ignored; each peak carries its time and signed error."""
    t = np.arange(0.0, 2.0, 1e-3)
    v = np.where(t < 0.5, 1.0, np.where(t < 1.5, -1.0, 1.0))  # reversals at 0.5 and 1.5 s
    err = np.zeros_like(t)
    err[(t > 0.5) & (t < 0.52)] = 0.6  # inside the 1 arcsec band: window 0, spike 0.6
    err[(t > 1.6) & (t < 1.62)] = -9.0  # after the second reversal, inside its window
    err[(t > 1.8) & (t < 1.82)] = 0.9  # back inside the band: not the spike
    m = reversal_metrics(t, err, np.zeros_like(t), v, band=1.0)
    assert m["spikes"] == [0.6, 9.0] and m["peak_errors"] == [0.6, -9.0]
    assert 0.5 < m["peak_times_s"][0] < 0.52 and 1.6 < m["peak_times_s"][1] < 1.62
    assert m["windows_s"][0] == 0.0 and 0.1 < m["windows_s"][1] < 0.13
