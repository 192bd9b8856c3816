"""The experiments, one entry each: what the CLI, the commands, the comparison matrix, the sweep cases and the
tuning cost read about them.

An :class:`Experiment` gives its name (the subcommand, the case's
``experiment``, the JSON file ``<name>.json``), its run function, its
subcommand's help, example and options (:class:`Option`: the argparse
argument's flag, type, default, help and the bound its type checks), the
options of a sweep case (:class:`CaseOption`, with their ranges), the JSON
keys of its metrics (units: :func:`harness.units.key_unit`), its columns in
the comparison matrix (:class:`Column`) and its terms in the tuning cost
(:class:`CostTerm`).  Adding an experiment is one entry in
:data:`EXPERIMENTS` and its run function; ``tests/harness/experiments/test_registry.py``
checks each entry against the modules that read it.

This module is data only (no FMU, no python-control): the CLI reads it to
build its parser.  The order of :data:`EXPERIMENTS` is the order of the
subcommands in the help, of the experiments a sweep case can name, and of
the comparison matrix's experiments (those the short matrix runs first,
then the others).
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass

from harness.metrics.keys import LOAD_REVERSAL, REVERSAL, REVERSAL_SPIKE, SWEEP_ALIASES

#: The ISO 230-2 figures the matrix and the sweep report, by the standard's symbol.
ISO_SYMBOLS = ("A", "B", "R", "E", "M")


def iso_key(symbol: str) -> str:
    """The matrix and sweep key of an ISO 230-2 figure: ``A`` -> ``iso_A_arcsec``."""
    return f"iso_{symbol}_arcsec"


@dataclass(frozen=True)
class Option:
    """One option of an experiment's subcommand, as :mod:`harness.cli` adds it to the parser.

    ``kind`` names the argument type (:data:`harness.cli.ARGUMENT_TYPES`):
    ``positive`` (finite, > 0), ``non_negative`` (finite, >= 0), ``finite``,
    ``angles`` (degrees, comma-separated, parsed to rad), ``count`` (an
    integer >= ``minimum``), ``numbers`` (comma-separated, each of kind
    ``item``) or ``choice`` (one of ``choices``).  ``default`` is what
    argparse is given (a string default goes through the type, as typed).
    """

    flag: str
    kind: str
    default: object
    help: str
    minimum: int | None = None
    item: str | None = None
    choices: tuple | None = None


@dataclass(frozen=True)
class CaseOption:
    """One option of a sweep case's experiment (``options.<name>`` in a case file); angles in deg, times in s.

    A number must lie in ``(low, high]`` (``[low, high]`` when ``low_included``);
    an integer ``low`` makes it a count, a whole number in ``[low, high]``.
    A string must be one of ``choices``.
    """

    name: str
    default: object
    low: float | None = None
    high: float | None = None
    low_included: bool = False
    choices: tuple | None = None

    @property
    def bounds(self) -> tuple | None:
        """``(low, high)``, or None for an option without a range (a string)."""
        return None if self.low is None else (self.low, self.high)


@dataclass(frozen=True)
class Column:
    """A column of the comparison matrix: JSON key, heading, decimals, and the factor from the key's unit."""

    key: str
    label: str
    digits: int = 2
    scale: float = 1.0


@dataclass(frozen=True)
class CostTerm:
    """A term of the tuning cost J: its name in ``cost_weights``, the sweep metric it weighs, its weight, and its
    heading and decimals in the tuning report's table."""

    name: str
    metric: str
    weight: float
    label: str
    digits: int


@dataclass(frozen=True)
class Experiment:
    """One experiment; the fields a reader does not use are empty (see the module docstring).

    ``run``: ``"module:function"`` of the function that runs it on a master
    (:meth:`function`); ``case_run`` and ``cell_run`` likewise name the
    functions that run it as a sweep case (``(master, config, options) ->
    metrics``) and as a matrix cell's experiment (``(master, config, scope)
    -> (result, record)``).  ``command``: the :mod:`harness.commands` function
    of its subcommand (None: no subcommand).  ``closed_loop``: the
    subcommand takes the drive and loop options (``--drive``, ``--loop``,
    ``--controller``, ``--torque-limit``, ``--tension``).  ``case_options``:
    None where a sweep case cannot name it.  ``metrics``: the keys of a sweep
    row's ``m.<key>`` columns.  ``matrix``: its name in a matrix row's
    ``raw`` and ``experiment_status`` (None: not in the matrix), with the
    row's ``figures``, the printed ``columns`` and ``in_short``, whether the
    short matrix runs it; ``result_keys`` maps a figure to its key in the
    experiment's result where the two differ.
    """

    name: str
    run: str
    case_run: str | None = None
    cell_run: str | None = None
    summary: str = ""
    example: str = ""
    command: str | None = None
    closed_loop: bool = False
    options: tuple[Option, ...] = ()
    case_options: tuple[CaseOption, ...] | None = None
    metrics: tuple[str, ...] = ()
    matrix: str | None = None
    figures: tuple[str, ...] = ()
    columns: tuple[Column, ...] = ()
    in_short: bool = True
    result_keys: tuple[tuple[str, str], ...] = ()
    cost: tuple[CostTerm, ...] = ()

    def function(self, which: str = "run"):
        """The function that ``run``, ``case_run`` or ``cell_run`` names (imported on the call: its module may
        load fmpy or python-control)."""
        module, _, name = getattr(self, which).partition(":")
        return getattr(importlib.import_module(module), name)

    def result_key(self, figure: str) -> str:
        """The key of matrix figure ``figure`` in the experiment's result."""
        return dict(self.result_keys).get(figure, figure)

    def default_case_options(self) -> dict:
        """The sweep case's option defaults, by name, in their order."""
        return {o.name: o.default for o in self.case_options or ()}


#: An hour of simulated time at most, angles within one turn, counts that end.
_HOUR, _TURN, _COUNT = 3600.0, 360.0, 1000
_REVERSAL_COLUMNS = (Column(REVERSAL[0], "rev. spike"), Column(REVERSAL[1], "rev. delay ms", 0, 1e3),
                     Column(REVERSAL[2], "rev. RMS"))

EXPERIMENTS = (
    Experiment(
        "lost-motion", "harness.experiments.positioning:lost_motion",
        case_run="harness.campaigns.runner:lost_motion_case", cell_run="harness.experiments.matrix:lost_motion_cell",
        summary="approach positions from both sides; lost motion in arcsec (seconds)",
        example="--drive single-b20 --positions 0,90 --repeats 2", command="cmd_lost_motion", closed_loop=True,
        options=(Option("--positions", "angles", "0,90,200", "degrees, comma-separated"),
                 Option("--repeats", "count", 3, "approaches per side and position", minimum=1)),
        case_options=(CaseOption("positions_deg", [30.0], -_TURN, _TURN, low_included=True),
                      CaseOption("repeats", 1, 1, _COUNT)),
        metrics=("lost_motion_arcsec",),
        matrix="lost_motion", figures=("lost_motion_arcsec",), columns=(Column("lost_motion_arcsec", "lost motion"),)),
    Experiment(
        "iso230", "harness.experiments.positioning:iso230_test", case_run="harness.campaigns.runner:iso230_case",
        cell_run="harness.experiments.matrix:iso230_cell",
        summary="ISO 230-2 bidirectional positioning test of the rotary axis (seconds)",
        example="--drive double-ff --loop full --runs 3", command="cmd_iso230", closed_loop=True,
        options=(Option("--runs", "count", 5, "runs per direction (ISO: 5)", minimum=2),
                 Option("--n-targets", "count", 9, "number of targets (ISO: >= 8)", minimum=2),
                 Option("--targets", "angles", None,
                        "explicit targets in degrees, comma-separated (default: --n-targets irregular targets)")),
        case_options=(CaseOption("n_targets", 9, 1, _COUNT), CaseOption("runs", 5, 1, _COUNT)),
        metrics=tuple(iso_key(s) for s in ISO_SYMBOLS),
        matrix="iso230", figures=tuple(iso_key(s) for s in ISO_SYMBOLS),
        columns=tuple(Column(iso_key(s), f"ISO {s}") for s in ("A", "B", "R")), in_short=False,
        result_keys=tuple((iso_key(s), s) for s in ISO_SYMBOLS),
        cost=(CostTerm("A", iso_key("A"), 1.0, "A", 2),)),
    Experiment(
        "reversal", "harness.experiments.tracking:reversal", case_run="harness.campaigns.runner:reversal_case",
        cell_run="harness.experiments.matrix:reversal_cell",
        summary="sine or triangle tracking with reversals: spike, delay, RMS error (seconds)",
        example="--drive double-b20 --kind triangle --amplitude 1", command="cmd_reversal", closed_loop=True,
        options=(Option("--kind", "choice", "sine", "reference shape", choices=("sine", "triangle")),
                 Option("--amplitude", "positive", 0.5, "amplitude [deg]"),
                 Option("--cycles", "count", 3, "number of cycles (the first fades in from rest)", minimum=2),
                 Option("--band", "positive", 1.0,
                        "error band [arcsec] that ends a reversal's window (else the next reversal ends it)")),
        case_options=(CaseOption("kind", "sine", choices=("sine", "triangle")),
                      CaseOption("amplitude_deg", 0.5, 0.0, 180.0), CaseOption("frequency", 0.5, 0.0, 1000.0),
                      CaseOption("cycles", 2, 1, _COUNT)),
        metrics=(*REVERSAL, *SWEEP_ALIASES),
        matrix="reversal", figures=REVERSAL, columns=_REVERSAL_COLUMNS,
        cost=(CostTerm("spike", REVERSAL_SPIKE, 0.5, "spike", 1),)),
    Experiment(
        "load-reversal", "harness.experiments.tracking:load_reversal",
        cell_run="harness.experiments.matrix:load_reversal_cell",
        summary="servo-on load reversal: the table held while a load torque reverses, as a cutting force does "
                "(seconds)",
        example="--drive single-b20-bc --torque 300", command="cmd_load_reversal", closed_loop=True,
        options=(Option("--torque", "positive", 200.0, "table load amplitude [N.m]"),),
        matrix="load_reversal", figures=LOAD_REVERSAL,
        columns=(Column(LOAD_REVERSAL[0], "load peak"), Column(LOAD_REVERSAL[1], "load settled"))),
    Experiment(
        "preload", "harness.experiments.preload:preload_sweep",
        summary="preload sufficiency: lost motion under steady + alternating table load (seconds)",
        example="--preloads 1100,1150,1200", command="cmd_preload",
        options=(Option("--preloads", "numbers", "500,800,1000,1100,1200,1500,2000",
                        "assembly forces [N], comma-separated", item="non_negative"),
                 Option("--steady-load", "finite", -400.0, "steady table torque [N.m]"),
                 Option("--disturbance", "non_negative", 200.0, "alternating torque amplitude [N.m]"),
                 Option("--frequency", "positive", 10.0, "disturbance frequency [Hz]"),
                 Option("--backlash", "non_negative", 10.0, "gear-mesh half-gap b [um]"),
                 Option("--threshold", "positive", 0.5, "lost-motion threshold [arcsec]"))),
    Experiment(
        "step", "harness.campaigns.runner:step_response", case_run="harness.campaigns.runner:step_case",
        case_options=(CaseOption("amplitude_deg", 0.01, 0.0, 180.0), CaseOption("duration", 0.4, 0.0, _HOUR)),
        metrics=("overshoot_percent", "settling_time_s", "rise_time_s", "final_error_arcsec"),
        cost=(CostTerm("settling_s", "settling_time_s", 100.0, "settling", 3),)),
    Experiment(
        "rest", "harness.experiments.tracking:hold_at_rest", case_run="harness.campaigns.runner:rest_case",
        case_options=(CaseOption("target_deg", 0.0573, -_TURN, _TURN, low_included=True),
                      CaseOption("settle", 0.6, 0.0, _HOUR), CaseOption("observe", 0.6, 0.0, _HOUR)),
        metrics=("rest_amplitude_arcsec", "rest_period_s", "limit_cycle", "rest_error_arcsec")),
    Experiment(
        "tuning", "harness.campaigns.runner:tuning_case", case_run="harness.campaigns.runner:tuning_case",
        case_options=(CaseOption("step_amplitude_deg", 0.01, 0.0, 180.0), CaseOption("n_targets", 3, 1, _COUNT),
                      CaseOption("runs", 2, 1, _COUNT), CaseOption("sine_cycles", 2, 1, _COUNT)),
        metrics=(iso_key("A"), iso_key("B"), REVERSAL_SPIKE, "spike_arcsec", "settling_time_s", "overshoot_percent",
                 "cost")),
)

#: The experiments by name.
BY_NAME = {e.name: e for e in EXPERIMENTS}
#: The experiments with a subcommand, in the help's order.
COMMANDS = tuple(e for e in EXPERIMENTS if e.command)
#: The experiments a sweep case can name.
CASE_EXPERIMENTS = tuple(e for e in EXPERIMENTS if e.case_options is not None)
#: The comparison matrix's experiments, in a row's order: those the short matrix runs, then the others.
MATRIX = tuple(sorted((e for e in EXPERIMENTS if e.matrix), key=lambda e: not e.in_short))
#: The tuning cost's terms, in the order of ``cost_weights``.
COST_TERMS = tuple(t for e in EXPERIMENTS for t in e.cost)


def experiment(name: str) -> Experiment:
    """The entry of ``name``; an unknown name raises ``ValueError`` listing the known ones."""
    if name not in BY_NAME:
        raise ValueError(f"unknown experiment {name!r}; choose from {', '.join(BY_NAME)}")
    return BY_NAME[name]
