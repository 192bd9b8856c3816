"""The controller FMU's standard-library controller (fmu_src/double_worm_drive/controller.py) against the harness.

The harness builds its controllers with python-control (harness/servo/controllers.py,
harness/servo/laws.py); the FMU cannot import python-control, so it uses
explicit Tustin difference equations.  Both must give the same torques on the
same recorded signals, including saturation and both anti-windup schemes.
"""
import numpy as np
import pytest

from harness.servo.controllers import CascadeController, CascadeGains, DiscretePID, PIDGains
from harness.servo.laws import ElectricalBias, SynchronizedPair, DirectionSplit
from double_worm_drive.controller import PID, Controller, Law, direction_of, reference

DT = 1e-3
RNG = np.random.default_rng(11)
ERR = np.cumsum(RNG.standard_normal(600)) * 2e-4
VREF = np.sin(np.arange(600) * 0.03) * 0.05


@pytest.mark.parametrize("antiwindup", ["clamping", "backcalculation"])
@pytest.mark.parametrize("gains", [PIDGains(300.0, 1200.0, 20.0, 2.5e-3), PIDGains(5000.0, 2e5, 100.0, 3e-4),
                                   PIDGains(50.0)])
def test_pid_equals_the_python_control_pid_sample_by_sample(gains, antiwindup):
    harness = DiscretePID(gains, DT, u_max=2.0, antiwindup=antiwindup, k_ff=3.0)
    fmu = PID(gains.kp, gains.ki, gains.kd, gains.tf, DT, 2.0, 0 if antiwindup == "clamping" else 1, 3.0)
    saturated = 0
    for e, v in zip(ERR, VREF):
        expected = harness.step(e, v)
        assert fmu.output(e, v) == pytest.approx(expected, rel=1e-12, abs=1e-12)
        assert fmu.update(e, v) == pytest.approx(expected, rel=1e-12, abs=1e-12)
        saturated += harness.saturated
    if gains.ki:
        assert saturated > 50  # the run does exercise the limit and the anti-windup


def test_cascade_equals_the_harness_cascade():
    gains = CascadeGains(kv=60.0, kp_v=150.0, ki_v=5000.0)
    harness = CascadeController(gains, DT, u_max=5.0)
    fmu = Controller(1, PID(gains.kp_v, gains.ki_v, 0.0, 1e-3, DT, 5.0), gains.kv)
    motor = np.cumsum(RNG.standard_normal(600)) * 1e-5
    last = None
    for e, v, m in zip(ERR, VREF, motor):
        speed = 0.0 if last is None else (m - last) / DT
        last = m
        assert fmu.update(e, v, m) == pytest.approx(harness.step(e, v, speed), rel=1e-12, abs=1e-12)


def test_laws_equal_the_harness_laws():
    n = 240.0
    outputs = [{"motorA.angle": a, "motorB.angle": b}
               for a, b in zip(np.cumsum(RNG.standard_normal(300)) * 1e-3, np.cumsum(RNG.standard_normal(300)) * 1e-3)]
    sync = SynchronizedPair.for_plant(0.0015, n, dt=DT, feed_forward=DirectionSplit(2.5, 3.1))
    g = sync.gains
    fmu_sync = Law(3, sync.hold_torque, sync.drag_torque, sync=PID(g.kp, g.ki, g.kd, g.tf, DT, 20.0), total_ratio=n)
    bias = ElectricalBias(3.0, fade_torque=8.0)
    fmu_bias = Law(2, bias=3.0, fade=8.0)
    split = DirectionSplit(1.5, 0.7)
    fmu_split = Law(1, 1.5, 0.7)
    for k, y in enumerate(outputs):
        u, d = 10 * np.sin(k * 0.05), direction_of(VREF[k], 0.0)
        assert fmu_sync.update(u, d, y["motorA.angle"], y["motorB.angle"]) == pytest.approx(sync(u, d, y), rel=1e-12, abs=1e-12)
        assert fmu_bias.update(u, d, 0, 0) == pytest.approx(bias(u, d, y))
        assert fmu_split.update(u, d, 0, 0) == pytest.approx(split(u, d, y))


def test_built_in_references():
    assert reference(0, 1.0, 0.2, 0.3, 1.0, 1.0, 0.0) == (0.2, 0.3)
    ang, spd = reference(1, 0.125, 0, 0, 2.0, 2.0, 0.0)  # quarter period of a 2 Hz sine
    assert ang == pytest.approx(2.0) and spd == pytest.approx(0.0, abs=1e-12)
    assert reference(2, 0.5, 0, 0, 1.5, 0, 1.0) == (0.0, 0.0) and reference(2, 1.0, 0, 0, 1.5, 0, 1.0) == (1.5, 0.0)
