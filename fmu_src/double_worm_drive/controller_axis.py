"""The position controller as PositionController.fmu runs it: parameter values in, one step at a time.

:func:`axis_for` turns the controller FMU's parameter values (by name,
``double_worm_drive.controller_interface``) into an axis object whose
:meth:`step` takes the time and the measured angles and returns the FMU's
outputs.  ``controller.kind`` 0 and 1 are the 1 kHz baselines
(:mod:`double_worm_drive.controller`: PID or P-PI cascade and a torque law),
kind 2 the industrial servo (:mod:`.control.industrial`).  The pythonfmu slave and the
harness both step this object, so the harness runs what the FMU runs; the C twin
is ``c/position_controller.c``.  Standard library only.
"""
from __future__ import annotations

from .controller import PID, Controller, Law, direction_of, quantize, reference
from .controller_interface import servo_settings, validate
from .control.industrial import IndustrialServo

#: Outputs of :meth:`step`, in the order of controller_interface.OUTPUTS.
OUTPUT_NAMES = ("motorA.torque", "motorB.torque", "controller.u", "controller.reference", "controller.error")


class BaselineAxis:
    """Kinds 0 and 1: a position PID or a P-PI cascade, quantised encoders and a torque-distribution law."""

    def __init__(self, v: dict):
        dt, umax, aw = v["controller.sampleTime"], v["controller.torqueLimit"], int(v["controller.antiwindup"])
        if int(v["controller.kind"]) == 0:
            self.controller = Controller(0, PID(v["pid.kp"], v["pid.ki"], v["pid.kd"], v["pid.tf"], dt, umax, aw,
                                                v["pid.kff"]))
        else:
            self.controller = Controller(1, PID(v["cascade.kpv"], v["cascade.kiv"], 0.0, 1e-3, dt, umax, aw),
                                         v["cascade.kv"])
        sync = PID(v["sync.kp"], v["sync.ki"], v["sync.kd"], v["sync.tf"], dt, umax)
        self.law = Law(int(v["law.kind"]), v["law.holdTorque"], v["law.dragTorque"], v["law.biasTorque"],
                       v["law.fadeTorque"], sync, v["drive.totalRatio"], int(v["encoder.motorCounts"]))
        self.values = v

    def step(self, t: float, y: dict) -> tuple:
        """Inputs ``y`` (by name) sampled at ``t`` [s] -> (T_A, T_B, u, reference, error) [N.m, N.m, N.m, rad, rad]."""
        v = self.values
        n, counts = v["drive.totalRatio"], int(v["encoder.motorCounts"])
        motor = quantize(y["motorA.angle"], counts)
        if int(v["feedback.motors"]) == 2:
            motor = 0.5 * (motor + quantize(y["motorB.angle"], counts))
        motor /= n
        measured = motor if int(v["feedback.loop"]) == 0 else quantize(y["table.angle"], int(v["encoder.tableCounts"]))
        ref, v_ref = reference(int(v["reference.source"]), t, y["reference.angle"], y["reference.speed"],
                               v["reference.amplitude"], v["reference.frequency"], v["reference.startTime"])
        e = ref - measured
        u = self.controller.update(e, v_ref, motor)
        ta, tb = self.law.update(u, direction_of(v_ref, v["law.fadeSpeed"]), y["motorA.angle"], y["motorB.angle"])
        return ta, tb, u, ref, e


class IndustrialAxis:
    """Kind 2: the industrial servo; the IPO set point is the reference at the clocks that start an IPO period."""

    def __init__(self, v: dict):
        self.servo = IndustrialServo(servo_settings(v))
        self.values = v

    def step(self, t: float, y: dict) -> tuple:
        """Inputs ``y`` sampled at ``t`` [s] -> (T_A, T_B, T_A + T_B, set point, error) [N.m, N.m, N.m, rad, rad]."""
        v = self.values
        ref, v_ref = reference(int(v["reference.source"]), t, y["reference.angle"], y["reference.speed"],
                               v["reference.amplitude"], v["reference.frequency"], v["reference.startTime"])
        servo = self.servo
        ta, tb = servo.step(ref, v_ref, y["motorA.angle"], y["motorB.angle"], y["table.angle"])
        return ta, tb, ta + tb, servo.reference, servo.error


def axis_for(values: dict):
    """The axis of the parameter ``values`` (validated first: ``ValueError`` names the parameter)."""
    validate(values)
    return IndustrialAxis(values) if int(values["controller.kind"]) == 2 else BaselineAxis(values)
