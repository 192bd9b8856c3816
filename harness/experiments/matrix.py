"""Comparison matrix: every drive x loop, each cell measured by lost motion, reversal and ISO 230-2.

A cell is one named drive (:data:`harness.servo.drives.DRIVES`) in one loop
(``"semi"`` or ``"full"``) under the default servo of that loop
(:data:`harness.servo.defaults.DEFAULT_CONTROLLER`): the industrial servo at its
125 us clock in both loops (:mod:`double_worm_drive.control.industrial`, designed
by :mod:`harness.servo.industrial_design` for PM >= 45 deg and GM >= 6 dB);
``controllers`` adds the 1 kHz baselines (``pid``, ``cascade``).
:func:`measure_cell` runs the three experiments on it; :func:`compare` runs a
list of cells on a campaign backend (:mod:`harness.cosim.backends`: one
reused FMU instance per process; Ctrl-C stops the workers at once) and never
lets one failing cell stop the others: a failure becomes a row whose
``status`` holds the error message.

Cells that are not measurements.  A row's ``status`` is ``"ok"``, or:

* ``"jammed"``: a positioning run's table stopped farther from a target than
  the final approach (:func:`harness.experiments.positioning.run_status`):
  the drive did not follow the commanded traverse while the FMU accepted
  every step (the ``ebias-b20`` semi-closed ISO cycle, docs/results.md);
* ``"diverged"``: the FMU refused a step with its divergence guard (state
  non-finite or unbounded, or energy gained that no input supplied);
* ``"error: ..."``: anything else that stopped the cell.

The figures of a jammed or diverged experiment are ``None`` under their
usual keys; a jammed experiment's computed figures are kept under
``raw_figures``, and ``experiment_status`` and ``status_reason`` say which
experiment it was and why.  A jammed cell ran to its end and counts as
finished (:func:`finished`); a diverged one counts as failed, as before.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

from double_worm_drive.parameters import validate

from harness.cosim.backends import LocalBackend, load_error
from harness.cosim.master import SimulationError
from harness.experiments.positioning import APPROACH, JAMMED, OK, commission, iso230_test, lost_motion
from harness.experiments.registry import MATRIX
from harness.experiments.tracking import load_reversal, reversal
from harness.metrics.iso230 import rotary_targets
from harness.progress import ProgressCallback
from harness.servo.defaults import LOOPS, control_step, default_controller
from harness.servo.drives import ALIASES, BACKLASH_COMPENSATED, DRIVES, make_config
from harness.units import ARCSEC_PER_RAD

#: Drives of the matrix: preloaded double worm (plain and with friction feed-forward) at the default
#: gear-mesh gap, and every drive (those two, electrical bias, conventional) at half-gaps of 0, 5 and 20 um.
MATRIX_DRIVES = tuple(name for name in DRIVES if name not in ALIASES)
#: The demo's drives: the default drive, then every family at a 20 um half-gap and the gapless conventional.
DEMO_DRIVES = ("double", "double-b20", "double-ff-b20", "ebias-b20", "single-b20", "single-b0")


#: ``status`` of a cell whose FMU refused a step with its divergence guard.
DIVERGED = "diverged"
#: The figures of each experiment of a cell, by the experiment's name in ``raw`` and ``experiment_status``.
FIGURES = {e.matrix: e.figures for e in MATRIX}
#: What the mark in a table or figure means (printed under the table when a cell carries it).
MARK_NOTES = {
    JAMMED: f"the table stopped farther from a target than the final approach ({APPROACH * 1e3:g} mrad, "
            f"{APPROACH * ARCSEC_PER_RAD:.0f} arcsec): the drive jammed, so the figure is not a positioning error "
            "(the JSON keeps it under raw_figures)",
    DIVERGED: "the FMU refused a step with its divergence guard; nothing was measured",
}


#: What the plant FMUs log when their divergence guard refuses a step (``integrator.divergence_message``).
DIVERGENCE_LOG = "state diverged within the step"


def diverged(exc: BaseException) -> bool:
    """True if ``exc`` is the FMU refusing a communication step with its divergence guard."""
    if not isinstance(exc, SimulationError) or exc.step is None:
        return False
    return diverged_status(" ".join([str(exc), *exc.messages]))


def diverged_status(text: str) -> bool:
    """True if a row's ``status`` (or an error text) reports a step refused by the divergence guard."""
    return str(text) == DIVERGED or DIVERGENCE_LOG in str(text)


def finished(row: dict) -> bool:
    """True if the cell ran to its end: ``status`` ok or jammed (a jam is the drive's behaviour, not a fault)."""
    return row.get("status") in (OK, JAMMED)


def cell_mark(row: dict, key: str) -> str | None:
    """The mark that stands for figure ``key`` of ``row`` in tables and figures, or None for a measured value.

    ``"jammed"`` or ``"diverged"`` for a figure of such an experiment,
    ``"failed"`` for any figure of a row that failed otherwise.
    """
    status = row.get("status")
    if status not in (OK, JAMMED, DIVERGED):
        return "failed"
    for name, keys in FIGURES.items():
        if key in keys:
            mark = row.get("experiment_status", {}).get(name, OK)
            return None if mark == OK else mark
    return None


@dataclass(frozen=True)
class MatrixScope:
    """How much of each experiment a cell runs (angles in rad)."""

    positions: tuple = tuple(math.radians(d) for d in (0.0, 90.0, 200.0))
    repeats: int = 2
    sine_cycles: int = 3
    iso_targets: tuple | None = field(default_factory=lambda: tuple(rotary_targets(9)))
    iso_runs: int = 5


def lost_motion_cell(master, config, scope: MatrixScope, progress: ProgressCallback | None = None):
    """A cell's lost motion: at ``scope.positions``, ``scope.repeats`` approaches per side."""
    return lost_motion(master, config, list(scope.positions), repeats=scope.repeats, progress=progress)


def reversal_cell(master, config, scope: MatrixScope, progress: ProgressCallback | None = None):
    """A cell's sine reversal over ``scope.sine_cycles`` cycles."""
    return reversal(master, config, "sine", cycles=scope.sine_cycles)


def load_reversal_cell(master, config, scope: MatrixScope, progress: ProgressCallback | None = None):
    """A cell's servo-on load reversal at its default torque."""
    return load_reversal(master, config)


def iso230_cell(master, config, scope: MatrixScope, progress: ProgressCallback | None = None):
    """A cell's ISO 230-2 test at ``scope.iso_targets``, ``scope.iso_runs`` runs."""
    return iso230_test(master, config, list(scope.iso_targets), runs=scope.iso_runs)


#: The full matrix: lost motion at 3 positions x 2 repeats, 2 sine cycles, ISO 230-2 with 9 targets x 5 runs.
FULL = MatrixScope()
#: The demo's short matrix: lost motion at one position, one sine cycle, no ISO 230-2.
SHORT = MatrixScope(positions=(math.radians(30.0),), repeats=1, sine_cycles=2, iso_targets=None)


def measure_cell(master, drive: str, loop: str, scope: MatrixScope = FULL, controller: str | None = None,
                 step: float | None = None, progress: ProgressCallback | None = None) -> dict:
    """Lost motion, sine reversal and (if in scope) ISO 230-2 of one drive and loop on ``master``; arcsec and s.

    ``controller`` defaults to the loop's, ``step`` to the 1 kHz servo rate.
    ``master`` None (an FMU that did not load) gives an error row.  The row
    records the cell's complete plant parameters under ``plant``.
    """
    t0 = time.perf_counter()
    row = {"drive": drive, "loop": loop, "controller": controller, "requested_controller": controller,
           "step_s": step}
    try:
        controller = row["controller"] = default_controller(loop, controller)
        step = row["step_s"] = step or control_step(controller)
        if master is None:
            raise RuntimeError(load_error() or "no FMU instance")
        config = commission(master, make_config(drive, loop, step=step, controller=controller))
        row["gains"] = config.settings_report()
        row["plant"] = validate(config.plant)
        # the full scope (ISO 230-2 targets given) also runs the experiments the short matrix leaves out
        runs = [e for e in MATRIX if e.in_short or scope.iso_targets is not None]
        row["raw"] = dict.fromkeys(FIGURES)
        row["experiment_status"], reasons, raw_figures = {}, [], {}
        for entry in runs:
            name = entry.matrix
            try:
                result, _ = entry.function("cell_run")(master, config, scope, progress)
            except SimulationError as exc:
                if not diverged(exc):
                    raise
                row["experiment_status"][name] = DIVERGED
                reasons.append(f"{name}: {' '.join(str(exc).split())}")
                row.update(dict.fromkeys(FIGURES[name]))
                continue
            row["raw"][name] = result
            figures = {key: result[entry.result_key(key)] for key in FIGURES[name]}
            status = row["experiment_status"][name] = result.get("status", OK)
            if status == OK:
                row.update(figures)
            else:
                row.update(dict.fromkeys(figures))
                raw_figures.update(figures)
                reasons.append(f"{name}: the table stopped {result['largest_miss_arcsec']:.0f} arcsec from a "
                               f"target, beyond the {result['jam_limit_arcsec']:.0f} arcsec final approach")
        statuses = row["experiment_status"].values()
        row["status"] = DIVERGED if DIVERGED in statuses else JAMMED if JAMMED in statuses else OK
        if raw_figures:
            row["raw_figures"] = raw_figures
        if reasons:
            row["status_reason"] = "; ".join(reasons)
    except Exception as exc:  # noqa: BLE001 - a failed cell is a row, not the end of the matrix
        row["status"] = f"error: {' '.join(str(exc).split())}"
    row["wall_s"] = time.perf_counter() - t0
    return row


def cell_task(payload, master) -> dict:
    """Campaign-backend task: one cell, ``payload = (drive, loop, scope, controller, step)``."""
    drive, loop, scope, controller, step = payload
    return measure_cell(master, drive, loop, scope, controller, step)


def cells_of(drives, loops, controllers) -> list[tuple[str, str, str]]:
    """The (drive, loop, controller) cells of a matrix, in that nesting order, without the combinations that
    do not exist: backlash compensation (``-bc``) is offered semi-closed on the industrial servo only
    (a controller None is the loop's default)."""
    return [(d, lp, c) for d in drives for lp in loops for c in controllers
            if d not in BACKLASH_COMPENSATED or (lp == "semi" and default_controller(lp, c) == "industrial")]


def compare(fmu: str | Path, drives=MATRIX_DRIVES, loops=LOOPS, scope: MatrixScope = FULL, jobs: int = 1,
            controller: str | None = None, step: float | None = None,
            progress: ProgressCallback | None = None, backend=None, controllers=None) -> list[dict]:
    """Measure every (drive, loop, controller) cell of :func:`cells_of`; rows in that order.

    ``controllers`` (default: ``(controller,)``, None meaning each loop's default servo) are the servos;
    ``backend`` (default: :class:`LocalBackend` with ``jobs`` processes) runs the cells.
    """
    controllers = tuple(controllers) if controllers else (controller,)
    cells = cells_of(drives, loops, controllers)
    fmu = str(Path(fmu).resolve())
    backend = backend or LocalBackend(jobs)
    rows: dict = {}
    failed = 0
    payloads = [(d, lp, scope, c, step) for d, lp, c in cells]
    for row in backend.map(cell_task, payloads, fmu):
        rows[(row["drive"], row["loop"], row["requested_controller"])] = row
        failed += not finished(row)
        if progress:
            progress(len(rows), len(cells), failed)
    return [rows[c] for c in cells]


def _fmt(value, digits: int = 2, scale: float = 1.0) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "—"
    return f"{scale * value:.{digits}f}"


def format_matrix(rows: list[dict], markdown: bool = False) -> str:
    """The matrix as a text (or Markdown) table; angles in arcsec, delay in ms.

    A figure that is not a measurement reads ``jammed`` or ``diverged``
    (:func:`cell_mark`), and a note under the table says what the mark means.  With rows of more
    than one servo a ``servo`` column names each row's.
    """
    shown = [e for e in MATRIX if e.in_short or any(e.figures[0] in r or e.matrix in r.get("experiment_status", {})
                                                    for r in rows)]
    servos = len({r.get("controller") for r in rows}) > 1
    first = 3 if servos else 2
    columns = [c for e in shown for c in e.columns]
    head = ["drive", "loop"] + (["servo"] if servos else []) + [c.label for c in columns]
    lines, marks = [], []
    for r in rows:
        name = [r["drive"], r["loop"]] + ([str(r.get("controller"))] if servos else [])
        if not finished(r) and r.get("status") != DIVERGED:
            lines.append(name + [r["status"]] + [""] * (len(head) - first - 1))
            continue
        cells = list(name)
        for column in columns:
            mark = cell_mark(r, column.key)
            cells.append(mark if mark else _fmt(r.get(column.key), column.digits, column.scale))
            if mark and mark not in marks:
                marks.append(mark)
        lines.append(cells)
    notes = [f"{mark}: {MARK_NOTES[mark]}." for mark in marks]
    if markdown:
        out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        out += ["| " + " | ".join(c) + " |" for c in lines]
        return "\n".join(out + ([""] + notes if notes else []))
    widths = [max(len(str(x)) for x in col) for col in zip(head, *lines)]
    fmt = "  ".join(f"{{:{'<' if i < first else '>'}{w}}}" for i, w in enumerate(widths))
    table = [fmt.format(*head), "  ".join("-" * w for w in widths)] + [fmt.format(*c) for c in lines]
    return "\n".join(table + notes)
