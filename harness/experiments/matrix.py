"""Comparison matrix: every drive x loop, each cell measured by lost motion, reversal and ISO 230-2.

A cell is one named drive (:data:`harness.servo.drives.DRIVES`) in one loop
(``"semi"`` or ``"full"``) under the default servo of that loop
(:data:`harness.servo.defaults.DEFAULT_CONTROLLER`): in the semi-closed loop
the position PID on the motor encoder (collocated, 240 rad/s bandwidth), in
the fully closed loop the P-PI cascade
(:class:`harness.servo.controllers.CascadeController`: position from the
table encoder, velocity from the motor encoder), both designed by
python-control for PM >= 45 deg and GM >= 6 dB at a 1 kHz servo rate.
:func:`measure_cell` runs the three experiments on it; :func:`compare` runs a
list of cells on a campaign backend (:mod:`harness.cosim.backends`: one
reused FMU instance per process; Ctrl-C stops the workers at once) and never
lets one failing cell stop the others: a failure becomes a row whose
``status`` holds the error message.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

from double_worm_drive.parameters import validate

from harness.cosim.backends import LocalBackend, load_error
from harness.experiments.positioning import commission, iso230_test, lost_motion
from harness.experiments.tracking import load_reversal, reversal
from harness.metrics.iso230 import rotary_targets
from harness.metrics.keys import LOAD_REVERSAL, REVERSAL
from harness.progress import ProgressCallback
from harness.servo.defaults import LOOPS, control_step, default_controller
from harness.servo.drives import ALIASES, BACKLASH_COMPENSATED, DRIVES, make_config

#: Drives of the matrix: preloaded double worm (plain and with friction feed-forward) at the default
#: gear-mesh gap, and every drive (those two, electrical bias, conventional) at half-gaps of 0, 5 and 20 um.
MATRIX_DRIVES = tuple(name for name in DRIVES if name not in ALIASES)
#: The demo's drives: the default drive, then every family at a 20 um half-gap and the gapless conventional.
DEMO_DRIVES = ("double", "double-b20", "double-ff-b20", "ebias-b20", "single-b20", "single-b0")


@dataclass(frozen=True)
class MatrixScope:
    """How much of each experiment a cell runs (angles in rad)."""

    positions: tuple = tuple(math.radians(d) for d in (0.0, 90.0, 200.0))
    repeats: int = 2
    sine_cycles: int = 3
    iso_targets: tuple | None = field(default_factory=lambda: tuple(rotary_targets(9)))
    iso_runs: int = 5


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
        lm, _ = lost_motion(master, config, list(scope.positions), repeats=scope.repeats, progress=progress)
        rev, _ = reversal(master, config, "sine", cycles=scope.sine_cycles)
        held, _ = load_reversal(master, config)
        iso = None
        if scope.iso_targets is not None:
            iso, _ = iso230_test(master, config, list(scope.iso_targets), runs=scope.iso_runs)
        row.update({"lost_motion_arcsec": lm["lost_motion_arcsec"],
                    **{key: rev[key] for key in REVERSAL}, **{key: held[key] for key in LOAD_REVERSAL}})
        if iso is not None:
            row.update({f"iso_{k}_arcsec": iso[k] for k in ("A", "B", "R", "E", "M")})
        row["raw"] = {"lost_motion": lm, "reversal": rev, "load_reversal": held, "iso230": iso}
        row["status"] = "ok"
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
    do not exist: backlash compensation (``-bc``) is offered semi-closed on the industrial servo only."""
    return [(d, lp, c) for d in drives for lp in loops for c in controllers
            if d not in BACKLASH_COMPENSATED or (lp == "semi" and c == "industrial")]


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
        failed += row["status"] != "ok"
        if progress:
            progress(len(rows), len(cells), failed)
    return [rows[c] for c in cells]


def _fmt(value, digits: int = 2) -> str:
    return "—" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.{digits}f}"


def format_matrix(rows: list[dict], markdown: bool = False) -> str:
    """The matrix as a text (or Markdown) table; angles in arcsec, delay in ms."""
    with_iso = any("iso_A_arcsec" in r for r in rows)
    servos = len({r.get("controller") for r in rows}) > 1
    head = ["drive", "loop"] + (["servo"] if servos else []) + ["lost motion", "rev. spike", "rev. delay ms", "rev. RMS", "load peak", "load settled"]
    if with_iso:
        head += ["ISO A", "ISO B", "ISO R"]
    lines = []
    for r in rows:
        first = [r["drive"], r["loop"]] + ([str(r.get("controller"))] if servos else [])
        if r["status"] != "ok":
            lines.append(first + [r["status"]] + [""] * (len(head) - len(first) - 1))
            continue
        cells = first + [_fmt(r["lost_motion_arcsec"]), _fmt(r["reversal_spike_arcsec"]),
                 _fmt(1e3 * r["reversal_delay_s"], 0), _fmt(r["reversal_rms_arcsec"]),
                 _fmt(r.get("load_reversal_peak_arcsec")), _fmt(r.get("load_reversal_settled_arcsec"))]
        if with_iso:
            cells += [_fmt(r.get(f"iso_{k}_arcsec")) for k in ("A", "B", "R")]
        lines.append(cells)
    if markdown:
        out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        out += ["| " + " | ".join(c) + " |" for c in lines]
        return "\n".join(out)
    widths = [max(len(str(x)) for x in col) for col in zip(head, *lines)]
    fmt = "  ".join(f"{{:{'<' if i < (3 if servos else 2) else '>'}{w}}}" for i, w in enumerate(widths))
    return "\n".join([fmt.format(*head), "  ".join("-" * w for w in widths)] + [fmt.format(*c) for c in lines])
