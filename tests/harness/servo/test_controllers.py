"""PID controller (harness/servo/controllers.py) against python-control's own simulation."""
import control as ct
import numpy as np
import pytest

from harness.servo.controllers import DiscretePID, PIDGains


@pytest.mark.parametrize("gains", [PIDGains(50.0, 400.0, 0.8, 2e-3), PIDGains(30.0), PIDGains(20.0, 100.0)])
def test_unsaturated_pid_equals_forced_response_of_the_discrete_controller(gains):
    dt = 1e-3
    pid = DiscretePID(gains, dt)
    rng = np.random.default_rng(3)
    err = np.cumsum(rng.standard_normal(400)) * 1e-4  # a recorded-like error signal
    stepped = np.array([pid.step(e) for e in err])
    ref = ct.forced_response(ct.c2d(gains.transfer_function(), dt, "tustin"), T=np.arange(len(err)) * dt, U=err)
    np.testing.assert_allclose(stepped, ref.outputs, rtol=1e-12, atol=1e-12 * np.max(np.abs(ref.outputs)))


def test_saturation_and_clamping_antiwindup():
    pid = DiscretePID(PIDGains(10.0, 1000.0), 1e-3, u_max=1.0)
    out = [pid.step(1.0) for _ in range(200)]
    assert max(out) == 1.0
    integ = pid.x_i.copy()
    # with clamping the integrator stopped growing once saturated: reversing the error recovers at once
    assert abs(pid.integrator.output(0, integ, [0.0])[0]) < 2.0
    assert pid.step(-0.2) < 1.0


def test_backcalculation_bleeds_the_integrator():
    free = DiscretePID(PIDGains(10.0, 1000.0), 1e-3)
    bc = DiscretePID(PIDGains(10.0, 1000.0), 1e-3, u_max=1.0, antiwindup="backcalculation")
    for _ in range(300):
        free.step(1.0)
        bc.step(1.0)
    i_free = free.integrator.output(0, free.x_i, [0.0])[0]
    i_bc = bc.integrator.output(0, bc.x_i, [0.0])[0]
    assert i_bc < 0.1 * i_free


def test_bad_arguments():
    with pytest.raises(ValueError):
        DiscretePID(PIDGains(1.0), 0.0)
    with pytest.raises(ValueError):
        DiscretePID(PIDGains(1.0), 1e-3, antiwindup="magic")


def test_cascade_equals_forced_response_of_its_velocity_pi_on_the_velocity_error():
    """u = C_v(z) [Kv e + v_ref - v]: python-control simulates the same discrete PI on recorded signals."""
    from harness.servo.controllers import CascadeController, CascadeGains

    gains = CascadeGains(kv=60.0, kp_v=150.0, ki_v=5000.0)
    dt = 1e-3
    rng = np.random.default_rng(7)
    e = np.cumsum(rng.standard_normal(300)) * 1e-5
    v_ref = np.sin(np.arange(300) * 0.05) * 1e-2
    v = np.cumsum(rng.standard_normal(300)) * 1e-4
    cascade = CascadeController(gains, dt)
    stepped = np.array([cascade.step(a, b, c) for a, b, c in zip(e, v_ref, v)])
    c_v = ct.c2d(gains.velocity_pi.transfer_function(), dt, "tustin")
    ref = ct.forced_response(c_v, T=np.arange(300) * dt, U=gains.kv * e + v_ref - v)
    np.testing.assert_allclose(stepped, ref.outputs, rtol=1e-12, atol=1e-12 * np.max(np.abs(ref.outputs)))
    with pytest.raises(ValueError):
        CascadeController(CascadeGains(kv=1.0, kp_v=0.0), dt)


@pytest.mark.parametrize("antiwindup", ["clamping", "backcalculation"])
def test_saturated_pid_equals_python_control_stepping_with_the_same_antiwindup(antiwindup):
    """Plain-float stepping against python-control's own ``dynamics``/``output`` of the same systems.

    The reference steps the PD and integrator state spaces that python-control
    builds, with the saturation and anti-windup rule written out here (clamping:
    no integration while saturated and the error pushes further; back-calculation:
    integrator input e + (u_sat - u) / (Ki T_t)).
    """
    gains, dt, u_max = PIDGains(50.0, 4000.0, 0.8, 2e-3), 1e-3, 2.0
    pid = DiscretePID(gains, dt, u_max=u_max, antiwindup=antiwindup)
    pd, integ = pid.pd, pid.integrator
    x_pd, x_i = np.zeros(pd.nstates), np.zeros(integ.nstates)
    rng = np.random.default_rng(11)
    err = 0.05 * np.sin(np.arange(600) * 0.02) + np.cumsum(rng.standard_normal(600)) * 2e-4
    saturated = 0
    for e in err:
        u = float(pd.output(0.0, x_pd, [e])[0]) + float(integ.output(0.0, x_i, [e])[0])
        x_pd = pd.dynamics(0.0, x_pd, [e])
        u_sat = min(u_max, max(-u_max, u))
        saturated += u_sat != u
        if antiwindup == "clamping":
            if not (u_sat != u and e * u > 0):
                x_i = integ.dynamics(0.0, x_i, [e])
        else:
            x_i = integ.dynamics(0.0, x_i, [e + (u_sat - u) / (gains.ki * pid.tracking_time)])
        assert pid.step(e) == pytest.approx(u_sat, rel=1e-12, abs=1e-12 * u_max)
    assert 50 < saturated < 550  # the run saturates and recovers
