"""The controller FMU's public parameters, inputs and outputs: names, units, ranges, meanings.

These names are a released interface of ``PositionController.fmu``: keep
them.  Pure standard library.
"""
from __future__ import annotations

import math

#: (name, kind, unit, default, (low, high) or choices, description)
PARAMETERS = (
    ("controller.kind", "Integer", "1", 0, (0, 1), "0: position PID; 1: P position loop around a PI velocity loop"),
    ("controller.sampleTime", "Real", "s", 1e-3, (0.0, None), "Sample time T of the discretisation; must equal the communication step"),
    ("controller.torqueLimit", "Real", "N.m", 20.0, (0.0, None), "Saturation of the total torque demand u"),
    ("controller.antiwindup", "Integer", "1", 0, (0, 1), "0: clamping (conditional integration); 1: back-calculation"),
    ("pid.kp", "Real", "N.m/rad", 0.0, (0.0, None), "PID proportional gain (kind 0), per rad of table-angle error"),
    ("pid.ki", "Real", "N.m/(rad.s)", 0.0, (0.0, None), "PID integral gain (kind 0)"),
    ("pid.kd", "Real", "N.m.s/rad", 0.0, (0.0, None), "PID derivative gain (kind 0)"),
    ("pid.tf", "Real", "s", 1e-3, (0.0, None), "PID derivative filter time constant (kind 0)"),
    ("pid.kff", "Real", "N.m.s/rad", 0.0, (0.0, None), "Velocity feed-forward gain on the reference speed (kind 0)"),
    ("cascade.kv", "Real", "1/s", 0.0, (0.0, None), "Position-loop gain Kv (kind 1)"),
    ("cascade.kpv", "Real", "N.m.s/rad", 0.0, (0.0, None), "Velocity-loop proportional gain (kind 1), per rad/s at the table"),
    ("cascade.kiv", "Real", "N.m/rad", 0.0, (0.0, None), "Velocity-loop integral gain (kind 1)"),
    ("feedback.loop", "Integer", "1", 0, (0, 1), "0: semi-closed (motor encoder / total ratio); 1: fully closed (table encoder)"),
    ("feedback.motors", "Integer", "1", 1, (1, 2), "Motor encoders used: 1 motor A, 2 the mean of A and B"),
    ("drive.totalRatio", "Real", "1", 240.0, (0.0, None), "Motor angle per table angle N"),
    ("encoder.motorCounts", "Integer", "1", 2 ** 20, (1, None), "Motor encoder counts per revolution"),
    ("encoder.tableCounts", "Integer", "1", 2 ** 26, (1, None), "Table encoder counts per revolution"),
    ("law.kind", "Integer", "1", 0, (0, 3), "0 single motor; 1 direction split; 2 electrical bias; 3 synchronised pair"),
    ("law.holdTorque", "Real", "N.m", 0.0, (0.0, None), "Holding torque of laws 1 and 3"),
    ("law.dragTorque", "Real", "N.m", 0.0, (0.0, None), "Friction feed-forward in the direction of motion (laws 1 and 3)"),
    ("law.biasTorque", "Real", "N.m", 0.0, (0.0, None), "Electrical bias T_b0 (law 2)"),
    ("law.fadeTorque", "Real", "N.m", 0.0, (0.0, None), "Bias fades to 0 at |u| = this (law 2; 0: constant bias)"),
    ("law.fadeSpeed", "Real", "rad/s", 0.0, (0.0, None), "Direction signal fades linearly below this reference speed (0: sign)"),
    ("sync.kp", "Real", "N.m/rad", 0.0, (0.0, None), "Relative-angle PID of law 3, per rad of (phi_A - phi_B)/N"),
    ("sync.ki", "Real", "N.m/(rad.s)", 0.0, (0.0, None), "Relative-angle PID integral gain (law 3)"),
    ("sync.kd", "Real", "N.m.s/rad", 0.0, (0.0, None), "Relative-angle PID derivative gain (law 3)"),
    ("sync.tf", "Real", "s", 1e-3, (0.0, None), "Relative-angle PID derivative filter (law 3)"),
    ("reference.source", "Integer", "1", 0, (0, 2), "0: reference inputs; 1: built-in sine; 2: built-in step"),
    ("reference.amplitude", "Real", "rad", 0.0, (None, None), "Amplitude of the built-in sine or step"),
    ("reference.frequency", "Real", "Hz", 0.5, (0.0, None), "Frequency of the built-in sine"),
    ("reference.startTime", "Real", "s", 0.0, (None, None), "Start of the built-in sine or step"),
)
STRICT_POSITIVE = {"controller.sampleTime", "controller.torqueLimit", "drive.totalRatio", "pid.tf", "sync.tf"}
INPUTS = (("motorA.angle", "rad", "Motor A angle (plant output)"), ("motorB.angle", "rad", "Motor B angle (plant output)"),
          ("table.angle", "rad", "Table angle (plant output)"),
          ("reference.angle", "rad", "Table angle set point (reference.source 0)"),
          ("reference.speed", "rad/s", "Table speed set point (reference.source 0)"))
OUTPUTS = (("motorA.torque", "N.m", "Motor A torque command"), ("motorB.torque", "N.m", "Motor B torque command"),
           ("controller.u", "N.m", "Total torque demand after saturation"),
           ("controller.reference", "rad", "Table angle set point in use"),
           ("controller.error", "rad", "Set point minus measured table angle"))


def validate(values: dict) -> None:
    """Raise ValueError naming the first parameter outside its range."""
    for name, kind, unit, _default, rng, _desc in PARAMETERS:
        v = values[name]
        if kind == "Integer":
            lo, hi = rng
            if v != int(v) or (lo is not None and v < lo) or (hi is not None and v > hi):
                raise ValueError(f"parameter {name} = {v!r} out of range; allowed: integers "
                                 f"{lo if lo is not None else '-inf'} ... {hi if hi is not None else 'inf'}")
        else:
            lo, hi = rng
            bad = not math.isfinite(v) or (lo is not None and (v <= lo if name in STRICT_POSITIVE else v < lo)) \
                or (hi is not None and v > hi)
            if bad:
                allowed = "> 0" if name in STRICT_POSITIVE else (f">= {lo}" if lo is not None else "finite")
                raise ValueError(f"parameter {name} = {v!r} [{unit}] out of range; allowed: {allowed}")
