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
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Mapping

from harness.servo.defaults import DEFAULT_CONTROLLER, default_controller

EXPERIMENTS = ("step", "reversal", "lost-motion", "iso230", "rest", "tuning")
#: Default options per experiment (angles in degrees, times in s).
DEFAULT_OPTIONS = {
    "step": {"amplitude_deg": 0.01, "duration": 0.4},
    "reversal": {"kind": "sine", "amplitude_deg": 0.5, "frequency": 0.5, "cycles": 1},
    "lost-motion": {"positions_deg": [30.0], "repeats": 1},
    "iso230": {"n_targets": 9, "runs": 5},
    "rest": {"target_deg": 0.0573, "settle": 0.6, "observe": 0.6},
    "tuning": {"step_amplitude_deg": 0.01, "n_targets": 3, "runs": 2, "sine_cycles": 1},
}
@dataclass(frozen=True)
class Case:
    """One co-simulation: drive, loop, controller, gains, plant parameters, torque law, experiment."""

    drive: str = "double"
    loop: str = "semi"
    experiment: str = "step"
    controller: str | None = None  #: "pid" or "cascade"; default: PID semi-closed, cascade fully closed
    gains: Mapping = field(default_factory=dict)  #: overrides of the designed gains (kp, ki, kd, tf | kv, kp_v, ki_v)
    params: Mapping = field(default_factory=dict)  #: FMU parameter overrides
    law: str | None = None  #: torque-distribution law name (harness.servo.drives.LAWS); default: the drive's
    options: Mapping = field(default_factory=dict)  #: experiment options (DEFAULT_OPTIONS keys)
    step: float = 1e-3  #: communication and controller step [s]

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


def load_cases(path: str | Path) -> list[Case]:
    """Cases from a TOML file: a ``[base]`` table, an optional ``[grid]`` of axes, and/or ``[[case]]`` entries.

    Every ``[[case]]`` is merged onto ``[base]``; the ``[grid]`` axes expand
    ``[base]`` (and each ``[[case]]``) into their cartesian product.
    """
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib  # type: ignore[no-redef]

    path = Path(path)
    try:
        spec = tomllib.loads(path.read_text())
    except OSError as exc:
        raise ValueError(f"cannot read case file {path}: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"case file {path} is not valid TOML: {exc}") from None
    bad = sorted(set(spec) - {"base", "grid", "case"})
    if bad:
        raise ValueError(f"case file {path}: unknown table(s) {', '.join(bad)}; allowed: base, grid, case")
    base = spec.get("base", {})
    axes = spec.get("grid", {})
    entries = spec.get("case") or [{}]
    cases = []
    for entry in entries:
        d = json.loads(json.dumps(base))
        for k, v in entry.items():
            if k in ("gains", "params", "options"):
                d[k] = {**d.get(k, {}), **v}
            else:
                d[k] = v
        cases += grid(d, **axes) if axes else [Case.from_dict(d)]
    if not cases:
        raise ValueError(f"case file {path} defines no cases")
    return cases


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
        target = config.cascade if config.cascade is not None else config.gains
        allowed = {f.name for f in dataclasses.fields(target)}
        bad = sorted(set(case.gains) - allowed)
        if bad:
            raise ValueError(f"unknown gain(s) {', '.join(bad)} for the {controller} controller; "
                             f"allowed: {', '.join(sorted(allowed))}")
        new = dataclasses.replace(target, **{k: float(v) for k, v in case.gains.items()})
        if config.cascade is not None:
            config.cascade = new
        else:
            config.gains = new
    return config


def _options(case: Case) -> dict:
    if case.experiment not in EXPERIMENTS:
        raise ValueError(f"unknown experiment {case.experiment!r}; choose from {', '.join(EXPERIMENTS)}")
    opts = {**DEFAULT_OPTIONS[case.experiment], **case.options}
    bad = sorted(set(opts) - set(DEFAULT_OPTIONS[case.experiment]))
    if bad:
        raise ValueError(f"unknown option(s) {', '.join(bad)} for experiment {case.experiment!r}; "
                         f"allowed: {', '.join(DEFAULT_OPTIONS[case.experiment])}")
    return opts
