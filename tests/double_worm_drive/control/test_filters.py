"""Filters of the servo (double_worm_drive.control.filters) against independent references.

* python-control's ``forced_response`` of the *same* realisation (the biquad's (A, B, C, D)), stepped
  beside the module's own stepping: equal to a tolerance relative to the signal swing;
* the prewarped Tustin map is exact at the prewarping frequency: the discrete response there equals the
  continuous prototype's, |H(j w0)| = 1 / (2 zeta) for the PT2 and the depth for the band-stop
  (closed forms of the prototypes, not numbers taken from the code);
* out-of-range filters are refused with the quantity named.
"""
from __future__ import annotations

import cmath
import math

import control as ct
import numpy as np
import pytest

from double_worm_drive.control.filters import (BiquadState, band_stop, first_order_lowpass, lag_coefficient,
                                               second_order_lowpass)

DT = 125e-6


def _discrete(coeffs, f):
    z = cmath.exp(1j * 2 * math.pi * f * DT)
    return ((coeffs.b0 + coeffs.b1 / z + coeffs.b2 / z ** 2) / (1 + coeffs.a1 / z + coeffs.a2 / z ** 2))


@pytest.mark.parametrize("coeffs", [first_order_lowpass(250e-6, DT), second_order_lowpass(1500.0, 0.7, DT),
                                    band_stop(800.0, 0.3, 0.1, DT), band_stop(20.0, 0.05, 0.0, DT)],
                         ids=["pt1", "pt2", "notch", "light-notch-near-z1"])
def test_stepping_equals_forced_response_of_the_same_realisation(coeffs):
    a, b, c, d = coeffs.state_space()
    sys = ct.ss(np.array(a), np.array(b).reshape(2, 1), np.array(c).reshape(1, 2), [[d]], DT)
    rng = np.random.default_rng(7)
    u = np.cumsum(rng.normal(size=4000)) + 50.0 * np.sin(2 * math.pi * 30.0 * DT * np.arange(4000))
    reference = ct.forced_response(sys, T=DT * np.arange(len(u)), U=u).outputs.reshape(-1)
    state = BiquadState(coeffs)
    stepped = np.array([state.step(float(x)) for x in u])
    swing = np.ptp(u)
    assert np.max(np.abs(stepped - reference)) <= 1e-9 * swing


def test_prewarped_second_order_lowpass_has_the_prototype_gain_at_its_corner():
    for zeta in (0.3, 0.7, 1.0):
        coeffs = second_order_lowpass(1500.0, zeta, DT)
        assert abs(_discrete(coeffs, 1500.0)) == pytest.approx(1.0 / (2.0 * zeta), rel=1e-9)
        assert _discrete(coeffs, 0.0).real == pytest.approx(1.0, rel=1e-12)


def test_band_stop_reaches_its_depth_at_the_notch_and_passes_dc_and_nyquist():
    coeffs = band_stop(900.0, 0.4, 0.05, DT)
    assert abs(_discrete(coeffs, 900.0)) == pytest.approx(0.05, rel=1e-9)
    assert abs(_discrete(coeffs, 0.0)) == pytest.approx(1.0, rel=1e-12)
    assert abs(_discrete(coeffs, 1 / (2 * DT))) == pytest.approx(1.0, rel=1e-9)


def test_first_order_lowpass_is_first_order_and_has_minus_3_db_at_its_corner():
    t = 400e-6
    coeffs = first_order_lowpass(t, DT)
    assert coeffs.b2 == 0.0 and coeffs.a2 == 0.0  # no pole at z = -1 left over from the second-order map
    assert abs(_discrete(coeffs, 1 / (2 * math.pi * t))) == pytest.approx(1 / math.sqrt(2), rel=1e-9)


def test_lag_coefficient_is_the_exact_step_of_a_first_order_lag():
    assert lag_coefficient(2 * DT, DT) == pytest.approx(1 - math.exp(-0.5), rel=1e-15)
    assert lag_coefficient(0.0, DT) == 1.0


@pytest.mark.parametrize("make, text", [
    (lambda: second_order_lowpass(4000.0, 0.7, DT), "below the Nyquist"),
    (lambda: second_order_lowpass(5000.0, 0.7, DT), "below the Nyquist"),
    (lambda: second_order_lowpass(1000.0, -0.1, DT), "damping"),
    (lambda: band_stop(1000.0, 0.0, 0.1, DT), "width"),
    (lambda: band_stop(1000.0, 0.3, 1.5, DT), "depth"),
    (lambda: first_order_lowpass(-1e-3, DT), "time constant"),
    (lambda: first_order_lowpass(1e-5, DT), "below the Nyquist"),
])
def test_out_of_range_filters_are_refused_with_the_quantity_named(make, text):
    with pytest.raises(ValueError, match=text):
        make()
