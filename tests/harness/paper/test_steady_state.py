"""harness.paper.steady_state: Lyapunov exponent, Poincare period, spectrum and impact regime.

The chaotic reference is the clearance oscillator of Kahraman & Singh,
"Non-linear dynamics of a spur gear pair", J. Sound Vib. 142(1), 1990, 49-75,
in their backlash-scaled form (x = u / b, half-gap 1) with time-invariant
stiffness: x'' + 2 zeta x' + f(x) = F_m + F_a sin(Omega tau), zeta = 0.05,
F_m = 0.1 and alternating excitation e1 Omega^2 with e1 = 0.5 at primary
resonance Omega = 1, where that paper reports double-sided impacts and
chaos for large alternating excitation.  The only public parameter set we
hold (Kahraman & Singh, J. Sound Vib. 142(1), 1990, as used in public research codes) is the light-excitation one, which is
periodic; this case was chosen at the centre of a chaotic band
(0.8 < Omega < 1.3) and is checked here against an estimate that shares no
code with the estimator under test: two trajectories integrated with
scipy's DOP853 and renormalised every period.
"""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from harness.paper.oscillator import GearOscillator
from harness.paper.steady_state import classify, impact_regime, lyapunov, poincare_period, spectrum

CHAOTIC = dict(zeta=0.05, Omega=1.0, f0=0.1, ste=(0.5,), backlash=1.0)


def _two_trajectory_exponent(zeta, Omega, f0, e1, settle=150, periods=300, d0=1e-7):
    """Independent reference: scipy DOP853, dead zone written out here, Benettin renormalisation."""
    F = e1 * Omega ** 2

    def one(t, x, v):
        fx = x - 1 if x > 1 else (x + 1 if x < -1 else 0.0)
        return f0 + F * math.sin(Omega * t) - 2 * zeta * v - fx

    def rhs(t, y):
        return [y[1], one(t, y[0], y[1]), y[3], one(t, y[2], y[3])]

    T = 2 * math.pi / Omega
    kw = dict(method="DOP853", rtol=1e-10, atol=1e-12)
    s = solve_ivp(lambda t, y: rhs(t, list(y) * 2)[:2], (0, settle * T), [f0 + 1.0, 0.0], **kw)
    Y = list(s.y[:, -1]) + [s.y[0, -1] + d0, s.y[1, -1]]
    total = 0.0
    for p in range(periods):
        s = solve_ivp(rhs, ((settle + p) * T, (settle + p + 1) * T), Y, **kw)
        Y = s.y[:, -1]
        d = math.hypot(Y[2] - Y[0], Y[3] - Y[1])
        total += math.log(d / d0)
        Y = [Y[0], Y[1], Y[0] + (Y[2] - Y[0]) * d0 / d, Y[1] + (Y[3] - Y[1]) * d0 / d]
    return total / (periods * T)


@pytest.mark.parametrize("zeta,k_a", [(0.05, 0.0), (0.12, 0.0)])
def test_lyapunov_is_minus_zeta_on_a_periodic_linear_case(zeta, k_a):
    """Forced linear oscillator: both characteristic exponents are -zeta (complex pair)."""
    osc = GearOscillator(zeta=zeta, Omega=0.7, f0=1.0, stiffness=(k_a,), ste=(0.3,))
    lam = lyapunov(osc, (0.0, 0.0), settle_periods=20, periods=100)["exponent"]
    assert lam == pytest.approx(-zeta, rel=0.05)


def test_lyapunov_is_positive_on_the_cited_chaotic_clearance_oscillator():
    osc = GearOscillator(**CHAOTIC)
    lam = lyapunov(osc, (osc.f0 + 1.0, 0.0), settle_periods=150, periods=300)["exponent"]
    ref = _two_trajectory_exponent(0.05, 1.0, 0.1, 0.5)
    assert ref > 0.03  # the reference itself says chaotic
    assert lam > 0.03
    assert lam == pytest.approx(ref, rel=0.25)


def test_classify_labels_the_chaotic_and_the_preloaded_case():
    chaotic = classify(GearOscillator(**CHAOTIC), (1.1, 0.0), settle_periods=150, sample_periods=64,
                       lyap_periods=150)
    assert chaotic["label"] == "chaotic" and chaotic["impacts"] == "double-sided"
    assert chaotic["harmonic_fraction"] < 0.8  # broadband
    pre = GearOscillator(**{**CHAOTIC, "f0": 10.1})  # the preload's mean force closes the gap
    c = classify(pre, (11.1, 0.0), settle_periods=150, sample_periods=64, lyap_periods=100)
    assert c["label"] == "period-1" and c["impacts"] == "no impact"
    # linear in contact: the steady amplitude is the linear resonance e1 / (2 zeta) at Omega = 1
    assert c["amplitude"] == pytest.approx(0.5 / (2 * 0.05), rel=1e-3)


def test_poincare_period_on_synthetic_sections():
    k = np.arange(60)
    p3 = np.column_stack([np.cos(2 * np.pi * k / 3), np.sin(2 * np.pi * k / 3)])
    assert poincare_period(p3) == 3
    golden = np.column_stack([np.cos(2 * np.pi * k * 0.618034), np.sin(2 * np.pi * k * 0.618034)])
    assert poincare_period(golden) is None


def test_spectrum_finds_harmonic_and_non_harmonic_power():
    W = 0.5
    tau = np.linspace(0, 40 * 2 * np.pi / W, 40 * 64 + 1)
    pure = np.sin(W * tau) + 0.2 * np.sin(3 * W * tau)
    s = spectrum(tau, pure, W)
    assert s["harmonic_fraction"] > 0.999
    assert s["peaks"][0][0] == pytest.approx(1.0) and s["peaks"][0][1] == pytest.approx(1.0, rel=1e-3)
    sub = np.sin(W * tau) + np.sin(0.5 * W * tau)
    assert spectrum(tau, sub, W)["harmonic_fraction"] == pytest.approx(0.5, abs=0.01)


def test_impact_regime_from_the_gap():
    assert impact_regime(np.array([1.5, 2.0]), 1.0) == "no impact"
    assert impact_regime(np.array([0.5, 2.0]), 1.0) == "single-sided"
    assert impact_regime(np.array([-1.5, 2.0]), 1.0) == "double-sided"
    assert impact_regime(np.array([-5.0, 2.0]), 0.0) == "no impact"
