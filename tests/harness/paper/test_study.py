"""harness.paper.study: the paper's Table 1, eq. (10), Tables 3-4 and the rattle study, against independent references."""
import math

import numpy as np
import pytest

from harness.paper import bifurcation
from harness.paper import study as ps
from harness.paper.oscillator import reference


@pytest.fixture(scope="module")
def base():
    return ps.paper_oscillator()


def test_table1_rounds_to_the_paper():
    rows = ps.table1()["rows"]
    assert {r["symbol"] for r in rows} >= {"zeta", "k_a", "Omega", "f0", "f_a", "m_e", "F_m", "omega_0", "omega_e"}
    assert all(r["match"] for r in rows), [r for r in rows if not r["match"]]


def test_rk4_at_the_chosen_step_matches_the_adaptive_reference(base):
    """Stated tolerance: 1e-7 of max |x| over tau in [0, 600] at h = H_PAPER."""
    sol = ps.solve(base, 600.0, ps.H_PAPER)
    assert sol["h"] == pytest.approx(ps.H_PAPER)
    assert sol["error"] < 1e-7


def test_periodic_orbit_is_the_long_time_limit_of_an_independent_solver(base):
    """After 8 mesh periods (tau = 1160, e^(-58) of the transient left) DOP853 from x(0) sits on the orbit."""
    y_ss = ps.periodic_orbit(base)
    tau = np.array([0.0, 8 * base.period])
    x, v = reference(base, ps.X0, tau)
    assert x[-1] == pytest.approx(y_ss[0], abs=1e-6 * abs(y_ss[0]))
    assert v[-1] == pytest.approx(y_ss[1], abs=1e-6 * max(abs(y_ss[0]), 1.0))


def test_steady_amplitude_is_the_quasi_static_one_and_transient_decays_as_exp_minus_zeta_tau(base):
    """Omega = 0.043 << 1: x_ss ~ f0 / (1 + k_a cos Omega tau), half peak-to-peak f0 k_a / (1 - k_a^2).

    The deviation from x_ss decays as e^(-zeta tau), so the 1 % band is left at tau = ln(100) / zeta.
    """
    for zeta in (0.02, 0.06, 0.15):
        m = ps.response_metrics(base.with_(zeta=zeta))
        k, f0 = base.stiffness[0], base.f0
        assert m["ss_amplitude"] == pytest.approx(f0 * k / (1 - k * k), rel=0.01)
        assert m["transient_duration"] == pytest.approx(math.log(1 / ps.BAND) / zeta, rel=0.05)


def test_table4_largest_ka_is_periodic_not_chaotic(base):
    """b = 0 makes eq. (10) linear time-periodic; with |mu| < 1 its steady state is unique and T-periodic."""
    rows = ps.table4(base, 400.0, classify_cases=True)
    last = rows[-1]
    assert last["k_a"] == 0.4
    c = last["classification"]
    assert c["label"] == "period-1"
    assert c["floquet_exponent"] == pytest.approx(-base.zeta, abs=1e-6)
    assert c["lyapunov"] == pytest.approx(-base.zeta, rel=0.1)
    assert last["verdict"] == "does not reproduce"


def test_preloaded_frequency_response_is_the_linear_one_and_has_no_jumps():
    """Gap held closed by the preload: amplitude = e1 W^2 |H(W)| of the linear oscillator, up = down."""
    pre = ps.RATTLE_STRONG.with_(f0=ps.RATTLE_STRONG.f0 + ps.PRELOAD_F)
    grid = [0.5, 0.9, 1.0, 1.3]
    res = bifurcation.up_down(pre, grid, (pre.f0, 0.0), settle_periods=80, sample_periods=8)
    assert bifurcation.hysteresis(res) == []
    for r in res["up"]:
        W, z, e = r["Omega"], pre.zeta, pre.ste[0]
        assert r["amplitude"] == pytest.approx(e * W * W / abs(complex(1 - W * W, 2 * z * W)), rel=2e-3)
        assert r["impacts"] == "no impact" and r["period"] == 1


def test_conventional_gear_jumps_between_coexisting_branches():
    """Clearance (softening) nonlinearity: up and down sweeps settle on different branches somewhere."""
    res = bifurcation.up_down(ps.RATTLE_LIGHT, np.linspace(0.6, 0.9, 7), (1.1, 0.0), settle_periods=80,
                              sample_periods=16)
    assert bifurcation.hysteresis(res)
    assert {r["impacts"] for r in res["up"] + res["down"]} >= {"no impact", "single-sided"}


def test_dimensional_model_maps_onto_the_rattle_case():
    """The multi-DOF model at the mapped point: its dimensionless parameters, chaos and the preload's cure."""
    dim = ps.dimensional_study(periods_paper=50.0, rattle_periods=80)
    assert dim["paper"]["error"] < 1e-4
    conv, pre = dim["conventional"], dim["preloaded"]
    for key, want in (("zeta", 0.05), ("Omega", 1.0), ("f_a", 0.5), ("b", 1.0)):
        assert conv["dimensionless"][key] == pytest.approx(want, rel=1e-9)
    assert conv["dimensionless"]["f0"] == pytest.approx(0.1, rel=1e-9)
    assert conv["impacts"] == "double-sided" and conv["lyapunov"] > 0.03
    assert pre["impacts"] == "no impact" and pre["period"] == 1
    assert abs(pre["lyapunov"]) < 0.01  # neutral rigid-body rotation of the free gear pair


def test_first_order_parametric_response_of_a_preloaded_mesh():
    """At Omega = 1 the stiffness variation k1 cos(tau) acting on the static deflection x_s is a resonant force:
    first-order amplitude x_s |k1| / (2 zeta) (small k1, contact kept)."""
    osc = ps.RATTLE_STRONG.with_(f0=10.1, stiffness=(-0.02,), ste=())
    res = bifurcation.sweep(osc, [1.0], (10.1, 0.0), settle_periods=150, sample_periods=8)[0]
    assert res["impacts"] == "no impact"
    assert res["amplitude"] == pytest.approx(10.1 * 0.02 / (2 * 0.05), rel=0.03)


def test_preload_does_not_hold_the_flank_at_mesh_resonance_when_k_a_exceeds_2_zeta():
    """RATTLE_LIGHT has k1 = 0.2 > 2 zeta = 0.1: the first-order amplitude x_s k1 / (2 zeta) = 2 x_s exceeds
    x_s - b whatever the preload, so even the preloaded mesh separates near Omega = 1."""
    pre = ps.RATTLE_LIGHT.with_(f0=ps.RATTLE_LIGHT.f0 + ps.PRELOAD_F)
    x_s = pre.f0 + pre.backlash
    assert x_s * 0.2 / (2 * pre.zeta) > x_s - pre.backlash  # the estimate predicts separation
    res = bifurcation.sweep(pre, [0.9, 0.95, 1.0], (x_s, 0.0), settle_periods=100, sample_periods=8)
    assert all(r["impacts"] != "no impact" for r in res)
    far = bifurcation.sweep(pre, [1.5], (x_s, 0.0), settle_periods=100, sample_periods=8)[0]
    assert far["impacts"] == "no impact"  # away from the mesh resonances the preload holds
