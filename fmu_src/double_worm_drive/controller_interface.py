"""The controller FMU's public parameters, inputs and outputs: names, units, ranges, meanings.

These names are a released interface of ``PositionController.fmu``: keep
them.  Every entry is a :class:`~.variables.Variable`, the record of both
FMUs' variables; :data:`VARIABLES` is the FMU in value-reference order.  Pure
standard library.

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
from .variables import Variable

#: The parameters whose lower bound 0 is exclusive (> 0); the others' bounds are inclusive.
_STRICT_POSITIVE = ("controller.sampleTime", "controller.torqueLimit", "drive.totalRatio", "pid.tf", "sync.tf",
                    "motorA.torqueLimit", "motorB.torqueLimit")


def _parameter(name, kind, unit, default, rng, description):
    """A parameter record from (name, type, unit, default, (low, high), meaning)."""
    lo, hi = rng
    return Variable(name, kind, default, unit, lo, hi, low_open=name in _STRICT_POSITIVE, description=description,
                    described_as="unit")


def _input(name, unit, description, **extra):
    return Variable(name, "Real", 0.0, unit, description=description, causality="input", described_as="unit",
                    **extra)


def _output(name, unit, description):
    return Variable(name, "Real", None, unit, description=description, causality="output", described_as="unit")


PARAMETERS: tuple[Variable, ...] = (
    _parameter("controller.kind", "Integer", "1", 0, (0, 2),
               "0: position PID; 1: P position loop around a PI velocity loop; 2: industrial servo (servo.*, feedforward.*)"),
    _parameter("controller.sampleTime", "Real", "s", 1e-3, (0.0, None),
               "Sample time T of the discretisation (kind 2: the servo clock, 62.5e-6 ... 5e-4 s); must equal the "
               "communication step"),
    _parameter("controller.torqueLimit", "Real", "N.m", 20.0, (0.0, None), "Saturation of the total torque demand u (kinds 0, 1)"),
    _parameter("controller.antiwindup", "Integer", "1", 0, (0, 1), "0: clamping (conditional integration); 1: back-calculation"),
    _parameter("pid.kp", "Real", "N.m/rad", 0.0, (0.0, None), "PID proportional gain (kind 0), per rad of table-angle error"),
    _parameter("pid.ki", "Real", "N.m/(rad.s)", 0.0, (0.0, None), "PID integral gain (kind 0)"),
    _parameter("pid.kd", "Real", "N.m.s/rad", 0.0, (0.0, None), "PID derivative gain (kind 0)"),
    _parameter("pid.tf", "Real", "s", 1e-3, (0.0, None), "PID derivative filter time constant (kind 0)"),
    _parameter("pid.kff", "Real", "N.m.s/rad", 0.0, (0.0, None), "Velocity feed-forward gain on the reference speed (kind 0)"),
    _parameter("cascade.kv", "Real", "1/s", 0.0, (0.0, None), "Position-loop gain Kv (kind 1)"),
    _parameter("cascade.kpv", "Real", "N.m.s/rad", 0.0, (0.0, None), "Velocity-loop proportional gain (kind 1), per rad/s at the table"),
    _parameter("cascade.kiv", "Real", "N.m/rad", 0.0, (0.0, None), "Velocity-loop integral gain (kind 1)"),
    _parameter("feedback.loop", "Integer", "1", 0, (0, 1), "0: semi-closed (motor encoder / total ratio); 1: fully closed (table encoder)"),
    _parameter("feedback.motors", "Integer", "1", 1, (1, 2), "Motor encoders used: 1 motor A, 2 the mean of A and B"),
    _parameter("drive.totalRatio", "Real", "1", 240.0, (0.0, None), "Motor angle per table angle N"),
    _parameter("encoder.motorCounts", "Integer", "1", 2 ** 20, (1, None), "Motor encoder counts per revolution"),
    _parameter("encoder.tableCounts", "Integer", "1", 2 ** 26, (1, None), "Table encoder counts per revolution"),
    _parameter("law.kind", "Integer", "1", 0, (0, 3), "0 single motor; 1 direction split; 2 electrical bias; 3 synchronised pair"),
    _parameter("law.holdTorque", "Real", "N.m", 0.0, (0.0, None), "Holding torque of laws 1 and 3"),
    _parameter("law.dragTorque", "Real", "N.m", 0.0, (0.0, None), "Friction feed-forward in the direction of motion (laws 1 and 3)"),
    _parameter("law.biasTorque", "Real", "N.m", 0.0, (0.0, None), "Electrical bias T_b0 (law 2)"),
    _parameter("law.fadeTorque", "Real", "N.m", 0.0, (0.0, None), "Bias fades to 0 at |u| = this (law 2; 0: constant bias)"),
    _parameter("law.fadeSpeed", "Real", "rad/s", 0.0, (0.0, None), "Direction signal fades linearly below this reference speed (0: sign)"),
    _parameter("sync.kp", "Real", "N.m/rad", 0.0, (0.0, None), "Relative-angle PID of law 3, per rad of (phi_A - phi_B)/N"),
    _parameter("sync.ki", "Real", "N.m/(rad.s)", 0.0, (0.0, None), "Relative-angle PID integral gain (law 3)"),
    _parameter("sync.kd", "Real", "N.m.s/rad", 0.0, (0.0, None), "Relative-angle PID derivative gain (law 3)"),
    _parameter("sync.tf", "Real", "s", 1e-3, (0.0, None), "Relative-angle PID derivative filter (law 3)"),
    _parameter("reference.source", "Integer", "1", 0, (0, 2), "0: reference inputs; 1: built-in sine; 2: built-in step"),
    _parameter("reference.amplitude", "Real", "rad", 0.0, (None, None), "Amplitude of the built-in sine or step"),
    _parameter("reference.frequency", "Real", "Hz", 0.5, (0.0, None), "Frequency of the built-in sine"),
    _parameter("reference.startTime", "Real", "s", 0.0, (None, None), "Start of the built-in sine or step"),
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
    """(field -> parameter name, parameter records) of a settings dataclass, from its schema."""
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
        rows.append(_parameter(name, kind, f.metadata["unit"], default, rng, f"{doc[:1].upper()}{doc[1:]} (kind 2)"))
    return names, tuple(rows)


#: ServoSettings field -> parameter, and FeedForward constant -> parameter.
SERVO_NAMES, _SERVO_ROWS = _setting_rows(ServoSettings, "servo", SHARED_SETTINGS)
FEEDFORWARD_NAMES, _FEEDFORWARD_ROWS = _setting_rows(FeedForward, "feedforward", SHARED_FEEDFORWARD)
#: The industrial servo's parameters.  They follow the outputs in value-reference order, so that the
#: released variables keep their value references.
SERVO_PARAMETERS: tuple[Variable, ...] = (
    _parameter("motorA.torqueLimit", "Real", "N.m", 20.0, (0.0, None), "Peak torque of motor A (kind 2)"),
    _parameter("motorB.torqueLimit", "Real", "N.m", 20.0, (0.0, None), "Peak torque of motor B (kind 2, double drives)"),
) + _SERVO_ROWS + _FEEDFORWARD_ROWS
ALL_PARAMETERS = PARAMETERS + SERVO_PARAMETERS
#: The name a servo setting's refusal gives it (``ServoSettings.validate``'s ``names``; the C twin's table).
MESSAGE_NAMES = {**SERVO_NAMES, **{f"feedforward.{f}": n for f, n in FEEDFORWARD_NAMES.items()}}


def defaults() -> dict:
    """Every parameter's default value, by name."""
    return {v.name: v.default for v in ALL_PARAMETERS}
INPUTS: tuple[Variable, ...] = (
    _input("motorA.angle", "rad", "Motor A angle (plant output)", display_unit="deg"),
    _input("motorB.angle", "rad", "Motor B angle (plant output)", display_unit="deg"),
    _input("table.angle", "rad", "Table angle (plant output)", display_unit="deg"),
    _input("reference.angle", "rad", "Table angle set point (reference.source 0)"),
    _input("reference.speed", "rad/s", "Table speed set point (reference.source 0)"))
OUTPUTS: tuple[Variable, ...] = (
    _output("motorA.torque", "N.m", "Motor A torque command"),
    _output("motorB.torque", "N.m", "Motor B torque command"),
    _output("controller.u", "N.m", "Total torque demand after saturation"),
    _output("controller.reference", "rad", "Table angle set point in use"),
    _output("controller.error", "rad", "Set point minus measured table angle"))
#: Every variable of the controller FMU in value-reference order (pythonfmu's registration order, from 0):
#: the servo's parameters follow the outputs, so that the released variables keep their value references.
VARIABLES: tuple[Variable, ...] = PARAMETERS + INPUTS + OUTPUTS + SERVO_PARAMETERS
#: The parameters whose lower bound is exclusive (> 0).
STRICT_POSITIVE = {v.name for v in ALL_PARAMETERS if v.low_open}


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
    for var in ALL_PARAMETERS:
        name, unit, lo, hi = var.name, var.unit, var.low, var.high
        v = values[name]
        if var.kind == "Integer":
            if v != int(v) or (lo is not None and v < lo) or (hi is not None and v > hi):
                raise ValueError(f"parameter {name} = {v!r} out of range; allowed: integers "
                                 f"{lo if lo is not None else '-inf'} ... {hi if hi is not None else 'inf'}")
        else:
            bad = not math.isfinite(v) or (lo is not None and (v <= lo if var.low_open else v < lo)) \
                or (hi is not None and v > hi)
            if bad:
                allowed = "> 0" if var.low_open else (f">= {lo}" if lo is not None else "finite")
                raise ValueError(f"parameter {name} = {v!r} [{unit}] out of range; allowed: {allowed}")
    if int(values["controller.kind"]) == 2:
        servo_settings(values).validate(MESSAGE_NAMES)
