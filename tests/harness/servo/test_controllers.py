"""The baselines' stepping (double_worm_drive/controller.py) against python-control, on the harness's gains.

The gains are harness/servo/controllers.py's data; the stepping is the specification the
controller FMU runs.  python-control's ``forced_response`` of ``c2d(C, dt, "tustin")`` is the
same linear controller in another realisation (its canonical state space), so the two agree to
rounding: the tolerance is relative to the signal's swing.  Saturation and both anti-windup rules
are checked against python-control's own ``dynamics``/``output`` of the PD part and the
integrator, with the rule written out here.
"""
import control as ct
import numpy as np
import pytest

from double_worm_drive.controller import PID, Controller

from harness.servo.controllers import CascadeGains, PIDGains

DT = 1e-3


def _pid(gains: PIDGains, u_max: float = 1e30, antiwindup: int = 0, k_ff: float = 0.0) -> PID:
    return PID(gains.kp, gains.ki, gains.kd, gains.tf, DT, u_max, antiwindup, k_ff)


@pytest.mark.parametrize("gains", [PIDGains(50.0, 400.0, 0.8, 2e-3), PIDGains(30.0), PIDGains(20.0, 100.0)])
def test_unsaturated_pid_equals_forced_response_of_the_discrete_controller(gains):
    pid = _pid(gains)
    rng = np.random.default_rng(3)
    err = np.cumsum(rng.standard_normal(400)) * 1e-4  # a recorded-like error signal
    stepped = np.array([pid.update(e) for e in err])
    ref = ct.forced_response(ct.c2d(gains.transfer_function(), DT, "tustin"), T=np.arange(len(err)) * DT, U=err)
    swing = np.ptp(ref.outputs)
    assert swing > 0
    np.testing.assert_allclose(stepped, ref.outputs, rtol=0, atol=1e-10 * swing)


def test_output_evaluates_the_sample_without_advancing():
    pid = _pid(PIDGains(50.0, 400.0, 0.8, 2e-3), u_max=2.0)
    for e in np.linspace(-0.01, 0.02, 50):
        now = pid.output(e, 0.1)
        assert pid.update(e, 0.1) == now


def test_saturation_and_clamping_antiwindup():
    pid = _pid(PIDGains(10.0, 1000.0), u_max=1.0)
    out = [pid.update(1.0) for _ in range(200)]
    assert max(out) == 1.0
    # with clamping the integrator stopped growing once saturated: reversing the error recovers at once
    assert abs(pid.s) < 2.0
    assert pid.update(-0.2) < 1.0


def test_backcalculation_bleeds_the_integrator():
    free = _pid(PIDGains(10.0, 1000.0))
    bc = _pid(PIDGains(10.0, 1000.0), u_max=1.0, antiwindup=1)
    for _ in range(300):
        free.update(1.0)
        bc.update(1.0)
    assert bc.s < 0.1 * free.s


def test_bad_arguments():
    with pytest.raises(ValueError):
        PID(1.0, 0.0, 0.0, 1e-3, 0.0, 1.0)
    with pytest.raises(ValueError):
        PID(1.0, 0.0, 0.0, 1e-3, DT, 0.0)


def test_cascade_equals_forced_response_of_its_velocity_pi_on_the_velocity_error():
    """u = C_v(z) [Kv e + v_ref - v], v the motor's backward difference: python-control on the same signals."""
    gains = CascadeGains(kv=60.0, kp_v=150.0, ki_v=5000.0)
    rng = np.random.default_rng(7)
    e = np.cumsum(rng.standard_normal(300)) * 1e-5
    v_ref = np.sin(np.arange(300) * 0.05) * 1e-2
    motor = np.cumsum(np.cumsum(rng.standard_normal(300)) * 1e-7)
    cascade = Controller(1, PID(gains.kp_v, gains.ki_v, 0.0, 1e-3, DT, 1e30), gains.kv)
    stepped = np.array([cascade.update(a, b, m) for a, b, m in zip(e, v_ref, motor)])
    v = np.concatenate([[0.0], np.diff(motor) / DT])
    c_v = ct.c2d(gains.velocity_pi.transfer_function(), DT, "tustin")
    ref = ct.forced_response(c_v, T=np.arange(300) * DT, U=gains.kv * e + v_ref - v)
    np.testing.assert_allclose(stepped, ref.outputs, rtol=0, atol=1e-10 * np.ptp(ref.outputs))


@pytest.mark.parametrize("antiwindup", [0, 1])
def test_saturated_pid_equals_python_control_stepping_with_the_same_antiwindup(antiwindup):
    """Stepping against python-control's ``dynamics``/``output`` of the PD part and the integrator.

    The reference steps the two state spaces that python-control builds from the Tustin maps of
    Kp + Kd s / (T_f s + 1) and Ki / s, with the saturation and anti-windup rule written out here
    (clamping: no integration while saturated and the error pushes further; back-calculation:
    integrator input e + (u_sat - u) / (Ki T_t), T_t = sqrt(Ti Td)).
    """
    gains, u_max = PIDGains(50.0, 4000.0, 0.8, 2e-3), 2.0
    s = ct.tf("s")
    pd = ct.ss(ct.c2d(gains.kp + gains.kd * s / (gains.tf * s + 1), DT, "tustin"))
    integ = ct.ss(ct.c2d(gains.ki / s, DT, "tustin"))
    tracking = np.sqrt((gains.kp / gains.ki) * (gains.kd / gains.kp))
    pid = _pid(gains, u_max=u_max, antiwindup=antiwindup)
    x_pd, x_i = np.zeros(pd.nstates), np.zeros(integ.nstates)
    rng = np.random.default_rng(11)
    err = 0.05 * np.sin(np.arange(600) * 0.02) + np.cumsum(rng.standard_normal(600)) * 2e-4
    saturated = 0
    for e in err:
        u = float(pd.output(0.0, x_pd, [e])[0]) + float(integ.output(0.0, x_i, [e])[0])
        x_pd = pd.dynamics(0.0, x_pd, [e])
        u_sat = min(u_max, max(-u_max, u))
        saturated += u_sat != u
        if antiwindup == 0:
            if not (u_sat != u and e * u > 0):
                x_i = integ.dynamics(0.0, x_i, [e])
        else:
            x_i = integ.dynamics(0.0, x_i, [e + (u_sat - u) / (gains.ki * tracking)])
        assert pid.update(e) == pytest.approx(u_sat, rel=1e-10, abs=1e-10 * u_max)
    assert 50 < saturated < 550  # the run saturates and recovers
