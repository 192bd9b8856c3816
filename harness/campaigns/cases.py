"""Sweep cases: what one co-simulation runs, how a grid or a TOML file expands into cases, and their loop configuration.

A :class:`Case` names a drive, a loop, a controller, gain overrides, FMU
parameter overrides, a torque-distribution law and an experiment with its
options.
"""
from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Mapping

from harness.experiments.registry import CASE_EXPERIMENTS
from harness.servo.defaults import DEFAULT_CONTROLLER, default_controller

#: The experiments a case can name (:data:`harness.experiments.registry.CASE_EXPERIMENTS`).
EXPERIMENTS = tuple(e.name for e in CASE_EXPERIMENTS)
#: Default options per experiment (angles in degrees, times in s).
DEFAULT_OPTIONS = {e.name: e.default_case_options() for e in CASE_EXPERIMENTS}
_CASE_OPTIONS = [o for e in CASE_EXPERIMENTS for o in e.case_options]
#: Allowed values of the string options.
OPTION_CHOICES = {o.name: o.choices for o in _CASE_OPTIONS if o.choices}
#: Ranges (low, high) of the numeric options, low excluded but for the angles (:class:`CaseOption`); an option
#: of one name has one range in every experiment.
OPTION_RANGES = {o.name: o.bounds for o in _CASE_OPTIONS if o.bounds}
#: The numeric options whose range includes its low end.
_LOW_INCLUDED = {o.name for o in _CASE_OPTIONS if o.low_included}
#: Largest magnitude of a controller gain: beyond it the torque demand overflows (the torque limit is 20 N.m).
GAIN_MAX = 1e12


@dataclass(frozen=True)
class Case:
    """One co-simulation: drive, loop, controller, gains, plant parameters, torque law, experiment."""

    drive: str = "double"
    loop: str = "semi"
    experiment: str = "step"
    controller: str | None = None  #: "industrial", "pid" or "cascade"; default: DEFAULT_CONTROLLER (industrial)
    gains: Mapping = field(default_factory=dict)  #: overrides of the designed gains (ServoSettings | kp, ki, kd, tf | kv, kp_v, ki_v)
    params: Mapping = field(default_factory=dict)  #: FMU parameter overrides
    law: str | None = None  #: torque-distribution law name (harness.servo.drives.LAWS); default: the drive's
    options: Mapping = field(default_factory=dict)  #: experiment options (DEFAULT_OPTIONS keys)
    step: float | None = None  #: communication and controller step [s] (None: the controller's own)

    def to_dict(self) -> dict:
        return {"drive": self.drive, "loop": self.loop, "experiment": self.experiment,
                "controller": self.controller, "gains": dict(self.gains), "params": dict(self.params),
                "law": self.law, "options": dict(self.options), "step": self.step}

    @classmethod
    def from_dict(cls, d: Mapping) -> "Case":
        names = {f.name for f in dataclasses.fields(cls)}
        bad = sorted(set(d) - names)
        if bad:
            raise ValueError(f"unknown case field(s) {', '.join(bad)}; allowed: {', '.join(sorted(names))}")
        return cls(**dict(d))

    @property
    def key(self) -> str:
        """Stable 12-hex-digit identity of the case (its inputs, canonical JSON)."""
        blob = json.dumps(self.to_dict(), sort_keys=True, default=float)
        return hashlib.sha1(blob.encode()).hexdigest()[:12]

    def inputs(self) -> dict:
        """Flat input columns: drive, loop, ..., ``gain.<k>``, ``param.<name>``, ``opt.<k>``."""
        row = {"case": self.key, "drive": self.drive, "loop": self.loop, "experiment": self.experiment,
               "controller": self.controller or DEFAULT_CONTROLLER.get(self.loop, ""), "law": self.law or "",
               "step_s": self.step}
        row.update({f"gain.{k}": v for k, v in sorted(self.gains.items())})
        row.update({f"param.{k}": v for k, v in sorted(self.params.items())})
        row.update({f"opt.{k}": (json.dumps(v) if isinstance(v, (list, tuple)) else v)
                    for k, v in sorted(self.options.items())})
        return row


# --------------------------------------------------------------------------- building cases
def _set_path(d: dict, path: str, value) -> None:
    """Set ``gains.kp`` / ``params.mesh.backlash`` / ``options.cycles`` / ``drive`` in a case dict."""
    head, _, rest = path.partition(".")
    if head in ("gains", "params", "options") and rest:
        d[head] = {**d.get(head, {}), rest: value}
    elif not rest:
        d[head] = value
    else:
        raise ValueError(f"cannot set {path!r}: use a case field or gains.<k>, params.<name>, options.<k>")


def grid(base: Mapping | Case | None = None, **axes: Iterable) -> list[Case]:
    """Cartesian product of ``axes`` over ``base``; axis names are case fields or dotted paths.

    Dotted paths with dots inside the name go through a dict:
    ``grid(base, **{"gains.kp": [10, 20], "params.mesh.backlash": [0, 1e-5]})``.
    """
    base_d = base.to_dict() if isinstance(base, Case) else dict(base or {})
    names = list(axes)
    values = [list(axes[n]) for n in names]
    cases = []
    for combo in itertools.product(*values):
        d = json.loads(json.dumps(base_d))  # deep copy of plain data
        for n, v in zip(names, combo):
            _set_path(d, n, v)
        cases.append(Case.from_dict(d))
    return cases


def _read_spec(path: Path) -> dict:
    """The TOML document of a case file; unreadable or invalid files raise ``ValueError``."""
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib  # type: ignore[no-redef]

    try:
        spec = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ValueError(f"cannot read case file {path}: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise ValueError(f"case file {path} is not a UTF-8 text (TOML) file: byte {exc.start} "
                         f"(0x{exc.object[exc.start]:02x}) {exc.reason}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"case file {path} is not valid TOML: {exc}") from None
    if not spec:
        raise ValueError(f"case file {path} is empty: it has no [base], [grid] or [[case]] table (nothing was run)")
    bad = sorted(set(spec) - {"base", "grid", "case"})
    if bad:
        raise ValueError(f"case file {path}: unknown table(s) {', '.join(bad)}; allowed: base, grid, case")
    return spec


def _entry_dict(base: Mapping, entry: Mapping, where: str) -> dict:
    """``entry`` merged onto ``base`` (its gains, params and options tables key by key)."""
    d = json.loads(json.dumps(base))
    for k, v in entry.items():
        if k in ("gains", "params", "options"):
            if not isinstance(v, Mapping):
                raise ValueError(f"{where}: {k} must be a table, got {v!r}")
            d[k] = {**d.get(k, {}), **v}
        else:
            d[k] = v
    return d


def _expand(path: Path) -> list[tuple[Case, str]]:
    """Every case of a case file with where it comes from (``[[case]] 2``, ``grid drive='double'``)."""
    spec = _read_spec(path)
    base = spec.get("base", {})
    axes = spec.get("grid", {})
    for name, values in axes.items():
        if not isinstance(values, list) or not values:
            raise ValueError(f"case file {path}: grid axis {name!r} must be a non-empty list, got {values!r}")
    entries = spec.get("case") or [{}]
    cases = []
    for j, entry in enumerate(entries, 1):
        where = f"[[case]] {j}" if spec.get("case") else "[base]"
        try:
            d = _entry_dict(base, entry, where)
            expanded = grid(d, **axes) if axes else [Case.from_dict(d)]
        except ValueError as exc:
            raise ValueError(f"case file {path}: {where}: {exc}") from None
        combos = itertools.product(*axes.values()) if axes else [()]
        for case, combo in zip(expanded, combos):
            label = ", ".join(f"{n}={v!r}" for n, v in zip(axes, combo))
            cases.append((case, f"{where}, grid {label}" if label else where))
    if not cases:
        raise ValueError(f"case file {path} defines no cases")
    return cases


def load_cases(path: str | Path, validate: bool = False) -> list[Case]:
    """Cases from a TOML file: a ``[base]`` table, an optional ``[grid]`` of axes, and/or ``[[case]]`` entries.

    Every ``[[case]]`` is merged onto ``[base]``; the ``[grid]`` axes expand
    ``[base]`` (and each ``[[case]]``) into their cartesian product.  With
    ``validate`` every case is checked before any runs (:func:`case_problems`):
    the first problem raises ``ValueError`` in one line naming the case (its
    number and where in the file it comes from) and the offending key.
    """
    path = Path(path)
    expanded = _expand(path)
    if validate:
        check_cases(expanded, source=str(path))
    return [case for case, _ in expanded]


# --------------------------------------------------------------------------- validating cases
def _is_number(value) -> bool:
    """A finite int or float; an int beyond 2^53 is not exactly a float, and TOML allows 64-bit ones."""
    if isinstance(value, int) and not isinstance(value, bool):
        return abs(value) <= 2 ** 53
    return isinstance(value, float) and math.isfinite(value)


def _number_text(value) -> str:
    """What a non-number is, for a message: a 64-bit TOML integer beyond 2^53 says so."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 2 ** 53:
        return f"expected a finite number, got the integer {value} beyond 2^53 (not exactly a float)"
    return f"expected a finite number, got {value!r}"


def _range_problem(name: str, value) -> str | None:
    """Why the number ``value`` is outside :data:`OPTION_RANGES` of option ``name``, else None."""
    if name not in OPTION_RANGES:
        return None
    low, high = OPTION_RANGES[name]
    if isinstance(low, int):  # a count: a whole number in [low, high]
        ok = float(value).is_integer() and low <= value <= high
        allowed = f"a whole number in [{low}, {high}]"
    elif name in _LOW_INCLUDED:
        ok, allowed = low <= value <= high, f"[{low:g}, {high:g}]"
    else:
        ok, allowed = low < value <= high, f"({low:g}, {high:g}]"
    return None if ok else f"{value!r} is out of range; allowed: {allowed}"


def _option_problem(name: str, value, default) -> str | None:
    """Why ``value`` cannot be option ``name`` whose default is ``default`` (same JSON type), else None."""
    if isinstance(default, str):
        choices = OPTION_CHOICES.get(name)
        if not isinstance(value, str) or (choices and value not in choices):
            return f"expected {' or '.join(map(repr, choices)) if choices else 'a string'}, got {value!r}"
    elif isinstance(default, list):
        if not isinstance(value, list) or not value or not all(_is_number(v) for v in value):
            return f"expected a non-empty list of finite numbers, got {value!r}"
        return next((why for why in map(lambda v: _range_problem(name, v), value) if why), None)
    elif not _is_number(value):
        return _number_text(value)
    else:
        return _range_problem(name, value)
    return None


def _plant_problems(case: Case, base: Mapping) -> list[tuple[str, str]]:
    """Unknown FMU parameter names and out-of-range values of ``case.params`` on the drive's ``base``."""
    from double_worm_drive.parameters import SPECS, validate

    from harness.servo.defaults import EXPERIMENT_STEP

    found = []
    for name, value in case.params.items():
        if name not in SPECS:
            found.append((f"params.{name}", f"unknown FMU parameter {name!r} (docs/model.md lists them)"))
            continue
        if isinstance(value, int) and not isinstance(value, bool) and not _is_number(value):
            found.append((f"params.{name}", _number_text(value)))  # the FMI Integer is 32 bits, a Real 53
            continue
        try:
            SPECS[name].check(value)
        except ValueError as exc:
            found.append((f"params.{name}", str(exc)))
    if not found:
        try:
            validate({**base, **case.params, "solver.internalStep": EXPERIMENT_STEP})
        except ValueError as exc:
            found.append(("params", str(exc)))
    return found


def _name_problems(case: Case) -> list[tuple[str, str]]:
    """Unknown drive, loop, controller, torque law or experiment; a step that is not a positive number."""
    from harness.servo.defaults import LOOPS
    from harness.servo.drives import CONTROLLERS, DRIVES, LAWS

    checks = (("drive", case.drive, DRIVES, "drive"), ("loop", case.loop, LOOPS, "loop"),
              ("controller", case.controller, CONTROLLERS, "controller"), ("law", case.law, LAWS, "torque law"),
              ("experiment", case.experiment, EXPERIMENTS, "experiment"))
    found = [(key, f"unknown {what} {value!r}; choose from {', '.join(choices)}")
             for key, value, choices, what in checks
             if value not in choices and not (value is None and key in ("controller", "law"))]
    if case.step is not None and (not _is_number(case.step) or case.step <= 0):
        found.append(("step", f"expected a positive number of seconds, got {case.step!r}"))
    return found


def _options_problems(case: Case) -> list[tuple[str, str]]:
    """Option names the experiment does not have, and values of the wrong type."""
    defaults = DEFAULT_OPTIONS.get(case.experiment)
    if defaults is None:
        return []  # an unknown experiment is reported by _name_problems
    found = []
    for name, value in case.options.items():
        if name not in defaults:
            found.append((f"options.{name}", (f"unknown option {name!r} for experiment {case.experiment!r}; "
                                              f"allowed: {', '.join(defaults)}")))
        elif (why := _option_problem(name, value, defaults[name])) is not None:
            found.append((f"options.{name}", why))
    return found


def _gain_problems(case: Case) -> list[tuple[str, str]]:
    """Gain names the case's controller does not have, and values that are not finite numbers."""
    from harness.servo.controllers import CascadeGains, PIDGains

    from double_worm_drive.control.industrial import ServoSettings

    controller = case.controller or DEFAULT_CONTROLLER.get(case.loop)
    if controller not in ("pid", "cascade", "industrial"):
        return []  # an unknown loop or controller is reported by _name_problems
    kind = {"pid": PIDGains, "cascade": CascadeGains, "industrial": ServoSettings}[controller]
    allowed = [f.name for f in dataclasses.fields(kind) if f.name != "feedforward"]
    found = []
    for name, value in case.gains.items():
        if name not in allowed:
            found.append((f"gains.{name}", (f"unknown gain {name!r} for the {controller} controller; "
                                            f"allowed: {', '.join(allowed)}")))
        elif not _is_number(value):
            found.append((f"gains.{name}", _number_text(value)))
        elif not 0.0 <= value <= GAIN_MAX:
            why = " (a negative gain feeds the error back with the wrong sign)" if value < 0 else ""
            found.append((f"gains.{name}", f"{value!r} is out of range; allowed: [0, {GAIN_MAX:g}]{why}"))
        elif controller == "industrial":
            found += _servo_setting_problem(name, value)
    return found


def _servo_setting_problem(name: str, value) -> list[tuple[str, str]]:
    """The industrial servo's own range check of one setting (clock, cycles, filters, limits, window)."""
    from double_worm_drive.control.industrial import ServoSettings

    kind = {f.name: f.type for f in dataclasses.fields(ServoSettings)}[name]
    if kind in (int, "int") and value != int(value):
        return [(f"gains.{name}", f"{value!r} is not an integer")]
    try:
        dataclasses.replace(ServoSettings(), **{name: int(value) if kind in (int, "int") else float(value)}).validate()
    except ValueError as exc:
        return [(f"gains.{name}", str(exc))]
    return []


def _reference_problems(case: Case, base: Mapping) -> list[tuple[str, str]]:
    """A reversal reference beyond the table's travel or the drive's top speed (tracking.check_reversal_reference)."""
    if case.experiment != "reversal" or any(k.startswith("options.") for k, _ in _options_problems(case)):
        return []
    from harness.experiments.tracking import check_reversal_reference, total_ratio

    o = {**DEFAULT_OPTIONS["reversal"], **case.options}
    try:
        ratio = total_ratio({**base, **case.params})
        check_reversal_reference(o["kind"], math.radians(o["amplitude_deg"]), o["frequency"], ratio=ratio)
    except ValueError as exc:
        return [("options.amplitude_deg", str(exc))]
    return []


def case_problems(case: Case) -> list[tuple[str, str]]:
    """What stops ``case`` from running, as ``(key, message)`` pairs; empty when it can run.

    Checked without running anything: the drive, loop, controller, torque
    law and experiment names, the step (a positive number [s]), the option
    names and their types (:data:`DEFAULT_OPTIONS`), the gain names of the
    controller and their values (finite numbers), and the FMU parameter names
    and values on the drive's plant (:func:`double_worm_drive.parameters.validate`).
    """
    from harness.servo.drives import DRIVES

    found = _name_problems(case) + _options_problems(case) + _gain_problems(case)
    if case.drive in DRIVES:
        found += _plant_problems(case, DRIVES[case.drive][0])
        if not found:
            found += _reference_problems(case, DRIVES[case.drive][0])
    return found


def check_cases(cases: Iterable, source: str = "cases") -> None:
    """Raise ``ValueError`` (one line) naming the first invalid case and key, and how many more are invalid.

    ``cases``: :class:`Case` objects or ``(case, where)`` pairs, ``where``
    saying where in a file the case comes from.  Duplicate cases are invalid
    too (a sweep keys its rows by case).
    """
    pairs = [c if isinstance(c, tuple) else (c, "") for c in cases]
    bad = []
    seen: dict = {}
    for i, (case, where) in enumerate(pairs, 1):
        problems = case_problems(case)
        if case.key in seen and not problems:
            problems = [("case", f"duplicate of case {seen[case.key]} (same inputs, key {case.key})")]
        seen.setdefault(case.key, i)
        if problems:
            bad.append((i, where, problems))
    if not bad:
        return
    i, where, problems = bad[0]
    key, message = problems[0]
    total = sum(len(p) for _, _, p in bad)
    tail = f" ({len(bad)} invalid case(s), {total} problem(s) in all; nothing was run)" if total > 1 else \
        " (nothing was run)"
    label = f" ({where})" if where else ""
    raise ValueError(f"{source}: case {i} of {len(pairs)}{label}: {key}: {message}{tail}")


def case_options(case: Case) -> dict:
    """The case's experiment options merged onto :data:`DEFAULT_OPTIONS`; unknown names raise ``ValueError``."""
    if case.experiment not in EXPERIMENTS:
        raise ValueError(f"unknown experiment {case.experiment!r}; choose from {', '.join(EXPERIMENTS)}")
    opts = {**DEFAULT_OPTIONS[case.experiment], **case.options}
    bad = sorted(set(opts) - set(DEFAULT_OPTIONS[case.experiment]))
    if bad:
        raise ValueError(f"unknown option(s) {', '.join(bad)} for experiment {case.experiment!r}; "
                         f"allowed: {', '.join(DEFAULT_OPTIONS[case.experiment])}")
    return opts


def build_config(case: Case):
    """The :class:`harness.servo.loop.LoopConfig` of a case: designed gains with the case's overrides applied."""
    from harness.servo.drives import make_config

    controller = case.controller or default_controller(case.loop)
    config = make_config(case.drive, case.loop, overrides=dict(case.params), step=case.step, controller=controller,
                         law=case.law)
    if case.gains:
        target = config.servo or (config.cascade if config.cascade is not None else config.gains)
        allowed = {f.name for f in dataclasses.fields(target)} - {"feedforward"}
        bad = sorted(set(case.gains) - allowed)
        if bad:
            raise ValueError(f"unknown gain(s) {', '.join(bad)} for the {controller} controller; "
                             f"allowed: {', '.join(sorted(allowed))}")
        kinds = {f.name: f.type for f in dataclasses.fields(target)}
        new = dataclasses.replace(target, **{k: (int(v) if kinds[k] in (int, "int") else float(v))
                                             for k, v in case.gains.items()})
        if config.servo is not None:
            new.validate()
            config.servo = new
        elif config.cascade is not None:
            config.cascade = new
        else:
            config.gains = new
    return config

