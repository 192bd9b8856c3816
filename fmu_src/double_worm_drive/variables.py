"""The one record of an FMU variable, and the units the FMUs declare.

Pure standard library: this module is shipped inside both FMUs.

Every variable of both FMUs is a :class:`Variable`: the plant's parameters
(:data:`double_worm_drive.parameters.PARAMETERS`), its inputs, outputs and
calculated parameters (:mod:`double_worm_drive.signals`) and the
controller's interface (:mod:`double_worm_drive.controller_interface`).  The
pythonfmu slaves register their FMI variables from these records, the build
writes the modelDescription (unit, display unit, min/max) and the native
FMUs' C variable tables from them.  SI units throughout.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

#: SI base-unit exponents of every unit the FMUs use (FMI 2.0 section 2.2.2).
UNITS = {
    "1": {},
    "s": {"s": 1},
    "m": {"m": 1},
    "kg": {"kg": 1},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "m/s": {"m": 1, "s": -1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N/m": {"kg": 1, "s": -2},
    "N.s/m": {"kg": 1, "s": -1},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "N.m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
    "kg.m2": {"kg": 1, "m": 2},
    "J": {"kg": 1, "m": 2, "s": -2},
    "1/s": {"s": -1},
    "Hz": {"s": -1},
    "N.m/(rad.s)": {"kg": 1, "m": 2, "s": -3, "rad": -1},
    "m/rad": {"m": 1, "rad": -1},
}

#: Display units (FMI 2.0 section 2.2.2: value_display = factor * value + offset) offered per unit:
#: the angles rotary-table users read, micrometres for gaps and transmission errors.
DISPLAY_UNITS = {
    "rad": {"deg": 180.0 / 3.141592653589793, "arcsec": 648000.0 / 3.141592653589793},
    "m": {"um": 1e6, "mm": 1e3},
    "rad/s": {"deg/s": 180.0 / 3.141592653589793, "rpm": 60.0 / (2.0 * 3.141592653589793)},
}

#: FMI 2.0 types, causalities and the variability each causality takes when a record names none.
KINDS = ("Real", "Integer", "Boolean", "String")
CAUSALITIES = ("parameter", "calculatedParameter", "input", "output")


def value_text(value) -> str:
    """A value in a message, in the one format that the C twins print too.

    Numbers are ``format(x, '.17g')`` (C's ``%.17g``: 17 significant digits,
    exact for every double; ints print as integers), booleans ``true`` or
    ``false``, anything else its text in single quotes, unescaped.
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return format(value, ".17g")
    return f"'{value}'"


@dataclass(frozen=True)
class Variable:
    """One FMI variable: name, type, default, unit, valid range or choices, meaning, causality, display unit.

    ``kind``: the FMI type (Real, Integer, Boolean, String).  ``default``: the
    start value (None for an output or calculated parameter).  ``low``/``high``
    bound the value (``low_open``/``high_open`` make a bound exclusive);
    ``choices`` lists the allowed values of an Integer or String.
    ``variability`` defaults from the causality (parameters and calculated
    parameters fixed, inputs continuous, outputs continuous if Real, else
    discrete).  ``display_unit``: one of :data:`DISPLAY_UNITS` of the unit,
    the unit a tool shows by default.  ``described_as``: how the
    modelDescription's description reads (the released texts, per FMU):
    ``"meaning"`` the description alone, ``"unit"`` prefixed by ``[unit]``,
    ``"unit+range"`` also followed by the valid range.
    """

    name: str
    kind: str
    default: object = None
    unit: str = ""
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple = ()
    description: str = ""
    causality: str = "parameter"
    variability: str = ""
    display_unit: str = ""
    described_as: str = "meaning"

    def __post_init__(self):
        if self.kind not in KINDS or self.causality not in CAUSALITIES:
            raise ValueError(f"variable {self.name}: type {self.kind!r} or causality {self.causality!r} is not FMI 2.0's")
        if not self.variability:
            continuous = self.causality == "input" or (self.causality == "output" and self.kind == "Real")
            fixed = self.causality in ("parameter", "calculatedParameter")
            object.__setattr__(self, "variability", "fixed" if fixed else "continuous" if continuous else "discrete")
        if self.display_unit and self.display_unit not in DISPLAY_UNITS.get(self.fmi_unit, {}):
            raise ValueError(f"variable {self.name}: display unit {self.display_unit!r} is not one of {self.fmi_unit!r}")
        if self.described_as not in ("meaning", "unit", "unit+range"):
            raise ValueError(f"variable {self.name}: described_as {self.described_as!r}")

    @property
    def attr(self) -> str:
        """Python attribute name (and C member name): dots become underscores."""
        return self.name.replace(".", "_")

    @property
    def fmi_unit(self) -> str:
        """The unit in the modelDescription: "1" for a dimensionless value."""
        return self.unit or "1"

    @property
    def initial(self) -> str | None:
        """FMI ``initial``: "calculated" for outputs and calculated parameters, else the default (none written)."""
        return "calculated" if self.causality in ("output", "calculatedParameter") else None

    def bounds(self) -> tuple:
        """(min, max) of a Real or Integer for the modelDescription (None: unbounded): the range or the choices."""
        if self.kind not in ("Real", "Integer"):
            return None, None
        if self.choices:
            return min(self.choices), max(self.choices)
        return self.low, self.high

    def fmi_description(self) -> str:
        """The modelDescription's description attribute (:attr:`described_as`)."""
        if self.described_as == "meaning":
            return self.description
        text = f"[{self.fmi_unit}] {self.description}"
        return f"{text} Range {self.range_text()}." if self.described_as == "unit+range" else text

    def range_text(self) -> str:
        """Human-readable valid range, used in error messages and docs."""
        if self.choices:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.kind == "Boolean":
            return "true or false"
        lo = "-inf" if self.low is None else repr(self.low)
        hi = "inf" if self.high is None else repr(self.high)
        left = "(" if (self.low is None or self.low_open) else "["
        right = ")" if (self.high is None or self.high_open) else "]"
        return f"{left}{lo}, {hi}{right}"

    def rejection(self, value) -> str:
        """The message that refuses ``value``: name, value and allowed range, each with the unit.

        The native setup (c/drive_setup.c) builds the same text from the
        generated table, byte for byte.
        """
        unit = f" {self.unit}" if self.unit else ""
        return f"parameter {self.name} = {value_text(value)}{unit} is out of range; allowed: {self.range_text()}{unit}"

    def check(self, value) -> None:
        """Raise ``ValueError`` naming the parameter, its value and the range."""
        if self.kind == "String":
            ok = isinstance(value, str) and (not self.choices or value in self.choices)
        elif self.kind == "Boolean":
            ok = isinstance(value, bool)
        else:
            # numbers only (a bool counts as 0 or 1): a numeric string is refused, not parsed
            v = float(value) if isinstance(value, (int, float)) else math.nan
            ok = math.isfinite(v)
            if ok and self.kind == "Integer":
                ok = v == int(v)
            if ok and self.choices:
                ok = int(v) in self.choices
            if ok and self.low is not None:
                ok = v > self.low if self.low_open else v >= self.low
            if ok and self.high is not None:
                ok = v < self.high if self.high_open else v <= self.high
        if not ok:
            raise ValueError(self.rejection(value))
