"""harness.floquet: monodromy and multipliers against analytic cases."""
import cmath
import math

import numpy as np
import pytest
from scipy.linalg import expm

from harness.paper.floquet import floquet_exponent, monodromy, multipliers, stability_chart
from harness.paper.oscillator import GearOscillator


@pytest.mark.parametrize("zeta,Omega", [(0.05, 0.043), (0.05, 0.7), (0.15, 2.5), (0.0, 1.3)])
def test_constant_stiffness_multipliers_are_exp_lambda_T(zeta, Omega):
    """k_a = 0: mu = exp(lambda T), lambda = -zeta +- i sqrt(1 - zeta^2), and M = expm(A T)."""
    osc = GearOscillator(zeta=zeta, Omega=Omega, stiffness=(0.0,))
    T = osc.period
    M = monodromy(osc)
    A = np.array([[0.0, 1.0], [-1.0, -2 * zeta]])
    assert np.allclose(M, expm(A * T), atol=1e-9, rtol=1e-7)
    lam = complex(-zeta, math.sqrt(1 - zeta ** 2))
    expected = sorted([cmath.exp(lam * T), cmath.exp(lam.conjugate() * T)], key=lambda z: z.imag)
    got = sorted(multipliers(M), key=lambda z: z.imag)
    scale = abs(expected[0])
    for g, e in zip(got, expected):
        assert abs(g - e) < 1e-7 * max(scale, 1e-300) + 1e-12
    assert floquet_exponent(osc) == pytest.approx(-zeta, abs=1e-8)


def test_liouville_determinant_holds_with_stiffness_variation():
    osc = GearOscillator(zeta=0.05, Omega=1.7, stiffness=(0.6,))
    assert np.linalg.det(monodromy(osc)) == pytest.approx(math.exp(-2 * 0.05 * osc.period), rel=1e-8)


def test_principal_parametric_resonance_matches_first_order_theory():
    """x'' + 2 zeta x' + (1 + h cos Omega tau) x = 0 near Omega = 2 (Landau & Lifshitz, Mechanics, sec. 27).

    Undamped: unstable for |Omega - 2| < h / 2.  Damped, at Omega = 2:
    unstable when h > 4 zeta.
    """
    h = 0.1
    inside = [floquet_exponent(GearOscillator(zeta=0.0, Omega=2 + d, stiffness=(h,))) for d in (-0.03, 0.0, 0.03)]
    outside = [floquet_exponent(GearOscillator(zeta=0.0, Omega=2 + d, stiffness=(h,))) for d in (-0.08, 0.08)]
    assert all(e > 1e-3 for e in inside)
    assert all(abs(e) < 1e-6 for e in outside)  # undamped, stable: |mu| = 1
    assert floquet_exponent(GearOscillator(zeta=0.05, Omega=2.0, stiffness=(0.15,))) < 0
    assert floquet_exponent(GearOscillator(zeta=0.05, Omega=2.0, stiffness=(0.30,))) > 0


def test_stability_chart_marks_the_tongue_and_keeps_liouville():
    ch = stability_chart(0.02, [1.0, 2.0, 3.0], [0.0, 0.3], steps=1500)
    assert ch["mu_max"].shape == (2, 3)
    assert ch["mu_max"][1, 1] > 1 > ch["mu_max"][0, 1]  # Omega = 2: unstable only with k_a
    assert ch["liouville_error"] < 1e-6


def test_nonlinear_or_multi_harmonic_cases_are_refused():
    with pytest.raises(ValueError, match="backlash"):
        monodromy(GearOscillator(zeta=0.05, Omega=1.0, backlash=1.0))
    with pytest.raises(ValueError, match="one stiffness harmonic"):
        monodromy(GearOscillator(zeta=0.05, Omega=1.0, stiffness=(0.1, 0.1)))
