"""The controller FMU's public parameters, inputs and outputs: names, units, ranges, meanings.

These names are a released interface of ``PositionController.fmu``: keep
them.  Pure standard library.

``controller.kind`` 2 is the industrial servo (:mod:`double_worm_drive.control.industrial`).
Its settings are the parameters ``servo.<setting>`` and ``feedforward.<constant>`` (camel
case), written from the settings' schema, except the few that the baselines already name
(:data:`SHARED_SETTINGS`: the clock is ``controller.sampleTime``, the loop ``feedback.loop``
...).  :func:`servo_settings` and :func:`servo_parameters` are the one mapping between the
two, used by the FMUs and by the harness.
"""
from __future__ import annotations

import math
from dataclasses import fields

from .control.feedforward import FeedForward
from .control.industrial import SERVO_MAX_CYCLES, ServoSettings

#: (name, kind, unit, default, (low, high) or choices, description)
PARAMETERS = (
    ("controller.kind", "Integer", "1", 0, (0, 2),
     "0: position PID; 1: P position loop around a PI velocity loop; 2: industrial servo (servo.*, feedforward.*)"),
    ("controller.sampleTime", "Real", "s", 1e-3, (0.0, None),
     "Sample time T of the discretisation (kind 2: the servo clock, 62.5e-6 ... 5e-4 s); must equal the "
     "communication step"),
    ("controller.torqueLimit", "Real", "N.m", 20.0, (0.0, None), "Saturation of the total torque demand u (kinds 0, 1)"),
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

#: ServoSettings fields and FeedForward constants that the parameters above already name.
SHARED_SETTINGS = {"servo_clock": "controller.sampleTime", "loop": "feedback.loop", "motors": "feedback.motors",
                   "total_ratio": "drive.totalRatio", "motor_counts": "encoder.motorCounts",
                   "table_counts": "encoder.tableCounts", "torque_limit_a": "motorA.torqueLimit",
                   "torque_limit_b": "motorB.torqueLimit"}
SHARED_FEEDFORWARD = {"n_chains": "feedback.motors", "total_ratio": "drive.totalRatio"}
#: Integer settings with their ranges in the parameter table (ServoSettings.validate checks the rest).
_INTEGER_RANGES = {"ipo_cycles": (1, SERVO_MAX_CYCLES), "jerk_cycles": (1, SERVO_MAX_CYCLES),
                   "symmetrisation_delay": (0, SERVO_MAX_CYCLES)}


def _camel(name: str) -> str:
    head, *rest = name.split("_")
    return head + "".join(part[:1].upper() + part[1:] for part in rest)


def _setting_rows(cls, prefix: str, shared: dict) -> tuple[dict, tuple]:
    """(field -> parameter name, parameter rows) of a settings dataclass, from its schema."""
    names, rows = dict(shared), []
    defaults = cls()
    for f in fields(cls):
        if f.name in shared or f.name == "feedforward":
            continue
        name = f"{prefix}.{_camel(f.name)}"
        names[f.name] = name
        default = getattr(defaults, f.name)
        kind = "Integer" if isinstance(default, int) else "Real"
        rng = _INTEGER_RANGES.get(f.name, (None, None))
        doc = f.metadata["doc"]
        rows.append((name, kind, f.metadata["unit"], default, rng, f"{doc[:1].upper()}{doc[1:]} (kind 2)"))
    return names, tuple(rows)


#: ServoSettings field -> parameter, and FeedForward constant -> parameter.
SERVO_NAMES, _SERVO_ROWS = _setting_rows(ServoSettings, "servo", SHARED_SETTINGS)
FEEDFORWARD_NAMES, _FEEDFORWARD_ROWS = _setting_rows(FeedForward, "feedforward", SHARED_FEEDFORWARD)
#: The industrial servo's parameters.  They follow the outputs in value-reference order, so that the
#: released variables keep their value references.
SERVO_PARAMETERS = (
    ("motorA.torqueLimit", "Real", "N.m", 20.0, (0.0, None), "Peak torque of motor A (kind 2)"),
    ("motorB.torqueLimit", "Real", "N.m", 20.0, (0.0, None), "Peak torque of motor B (kind 2, double drives)"),
) + _SERVO_ROWS + _FEEDFORWARD_ROWS
ALL_PARAMETERS = PARAMETERS + SERVO_PARAMETERS
#: The name a servo setting's refusal gives it (``ServoSettings.validate``'s ``names``; the C twin's table).
MESSAGE_NAMES = {**SERVO_NAMES, **{f"feedforward.{f}": n for f, n in FEEDFORWARD_NAMES.items()}}


def defaults() -> dict:
    """Every parameter's default value, by name."""
    return {row[0]: row[3] for row in ALL_PARAMETERS}
STRICT_POSITIVE = {"controller.sampleTime", "controller.torqueLimit", "drive.totalRatio", "pid.tf", "sync.tf",
                   "motorA.torqueLimit", "motorB.torqueLimit"}
INPUTS = (("motorA.angle", "rad", "Motor A angle (plant output)"), ("motorB.angle", "rad", "Motor B angle (plant output)"),
          ("table.angle", "rad", "Table angle (plant output)"),
          ("reference.angle", "rad", "Table angle set point (reference.source 0)"),
          ("reference.speed", "rad/s", "Table speed set point (reference.source 0)"))
OUTPUTS = (("motorA.torque", "N.m", "Motor A torque command"), ("motorB.torque", "N.m", "Motor B torque command"),
           ("controller.u", "N.m", "Total torque demand after saturation"),
           ("controller.reference", "rad", "Table angle set point in use"),
           ("controller.error", "rad", "Set point minus measured table angle"))


def servo_settings(values: dict) -> ServoSettings:
    """The industrial servo's settings from the parameter values (by name)."""
    def value(name, default):
        return int(values[name]) if isinstance(default, int) else float(values[name])

    servo_defaults, ff_defaults = ServoSettings(), FeedForward()
    ff = FeedForward(**{f: value(n, getattr(ff_defaults, f)) for f, n in FEEDFORWARD_NAMES.items()})
    return ServoSettings(feedforward=ff, **{f: value(n, getattr(servo_defaults, f)) for f, n in SERVO_NAMES.items()})


def servo_parameters(settings: ServoSettings) -> dict:
    """The parameter values (by name) of the industrial servo ``settings``, with ``controller.kind`` 2.

    Raises ``ValueError`` when the inverse model's chains or ratio differ from the servo's, which share
    one parameter each.
    """
    p = {"controller.kind": 2, **{n: getattr(settings, f) for f, n in SERVO_NAMES.items()}}
    for f, n in FEEDFORWARD_NAMES.items():
        v = getattr(settings.feedforward, f)
        if n in p and p[n] != v:
            raise ValueError(f"the inverse model's {f} = {v!r} differs from the servo's {n} = {p[n]!r}; "
                             "the controller FMU has one parameter for both")
        p[n] = v
    return p


def validate(values: dict) -> None:
    """Raise ValueError naming the first parameter outside its range (kind 2: and the servo's settings)."""
    for name, kind, unit, _default, rng, _desc in ALL_PARAMETERS:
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
    if int(values["controller.kind"]) == 2:
        servo_settings(values).validate(MESSAGE_NAMES)
