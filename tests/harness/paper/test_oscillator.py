"""harness.gear_oscillator: fixed-step RK4 against analytic solutions and scipy's adaptive reference."""
import math

import numpy as np
import pytest

from harness.paper.oscillator import GearOscillator, reference, rk4, strobe


def _free_oscillator(zeta, x0, v0, tau):
    """Analytic x(tau) of x'' + 2 zeta x' + x = 0."""
    wd = math.sqrt(1 - zeta ** 2)
    return np.exp(-zeta * tau) * (x0 * np.cos(wd * tau) + (v0 + zeta * x0) / wd * np.sin(wd * tau))


def test_rk4_matches_the_analytic_damped_oscillator():
    osc = GearOscillator(zeta=0.05, Omega=0.3)
    tau, x, _ = rk4(osc, (0.5, 0.5), 100.0, 0.02)
    assert np.max(np.abs(x - _free_oscillator(0.05, 0.5, 0.5, tau))) < 1e-8


def test_rk4_matches_the_analytic_forced_steady_state():
    """x'' + 2 zeta x' + x = f0 + e W^2 sin(W tau): x_ss = f0 + |H| e W^2 sin(W tau - phi)."""
    z, W, f0, e = 0.05, 0.7, 2.0, 0.3
    osc = GearOscillator(zeta=z, Omega=W, f0=f0, ste=(e,))
    tau, x, _ = rk4(osc, (0.0, 0.0), 400.0, 0.02)  # e^(-0.05*400) ~ 2e-9 of the transient left
    H = 1 / complex(1 - W * W, 2 * z * W)
    exact = f0 + e * W * W * abs(H) * np.sin(W * tau + np.angle(H))
    late = tau > 350
    assert np.max(np.abs(x[late] - exact[late])) < 1e-6


@pytest.mark.parametrize("b", [0.0, 1.0])
def test_rk4_converges_at_fourth_order_to_the_reference(b):
    osc = GearOscillator(zeta=0.05, Omega=0.8, f0=0.3, stiffness=(0.2,), ste=(0.4,), backlash=b)
    errs = []
    for h in (0.04, 0.02):
        tau, x, _ = rk4(osc, (0.5, 0.5), 60.0, h, every=int(round(0.2 / h)))
        xr, _ = reference(osc, (0.5, 0.5), tau)
        errs.append(np.max(np.abs(x - xr)))
    order = math.log2(errs[0] / errs[1])
    # smooth system: 4th order; with the dead zone the kinks cost accuracy but it still converges
    assert order > (3.5 if b == 0 else 1.5), (errs, order)


def test_ste_weights_agree_for_one_harmonic_and_differ_by_n_squared_for_more():
    base = GearOscillator(zeta=0.05, Omega=0.3, ste=(1.0,), ste_weight="paper")
    tau = np.linspace(0, base.period, 101)
    assert np.allclose(base.excitation_at(tau), base.with_(ste_weight="inertial").excitation_at(tau), atol=0)
    two_p = base.with_(ste=(0.0, 1.0))
    two_i = two_p.with_(ste_weight="inertial")
    assert np.allclose(two_i.excitation_at(tau), 4 * two_p.excitation_at(tau))


def test_strobe_samples_once_per_period_and_continues():
    osc = GearOscillator(zeta=0.05, Omega=0.5, f0=1.0, ste=(0.2,))
    run = strobe(osc, (0.0, 0.0), 3, 4, per_period=64)
    assert run["poincare"].shape == (5, 2)
    assert run["tau"][0] == pytest.approx(3 * osc.period)
    assert run["state"] == [run["x"][-1], run["v"][-1]]


def test_bad_parameters_raise():
    with pytest.raises(ValueError, match="ste_weight"):
        GearOscillator(zeta=0.05, Omega=1.0, ste_weight="nope")
    with pytest.raises(ValueError, match="Omega"):
        GearOscillator(zeta=0.05, Omega=0.0)
    with pytest.raises(ValueError, match="backlash"):
        GearOscillator(zeta=0.05, Omega=1.0, backlash=-1)
