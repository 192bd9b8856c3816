"""Parameter sweeps: many closed-loop co-simulations, one table.

:func:`run_sweep` runs a list of :class:`~harness.campaigns.cases.Case` on a
backend (:mod:`harness.cosim.backends`) and returns a pandas DataFrame
with one row per case: the case key, its inputs, its metrics, its run time
(total and inside fmi2DoStep) and a status: ``ok``, ``jammed`` (a positioning run whose table never
reached a target: its figures are null under ``m.<key>`` and kept under ``raw.<key>``), ``diverged``
(the FMU's divergence guard refused a step; ``status_reason`` says where) or ``error: <message>``.
A failing case is a row; it never stops the sweep.

Results stream to ``<out>/sweep.jsonl`` as cases finish; ``resume=True``
skips the cases that finished ``ok`` in that file (failed ones run again).
At the end the table is written as ``sweep.csv`` and, if pyarrow is
installed, ``sweep.parquet`` (:mod:`harness.campaigns.tables`).  Ctrl-C
stops the sweep, saves the table of the cases that finished and raises
:class:`SweepInterrupted` (a ``KeyboardInterrupt``) whose message says how
to continue (``--resume``).
"""
from __future__ import annotations

import contextlib
import json
import math
import os
import time
from pathlib import Path

import numpy as np

from harness.cosim.backends import LocalBackend, load_error, sigint_ignored
from harness.campaigns.cases import Case, build_config, case_options
from harness.campaigns.cost import tuning_cost
from harness.cosim.master import require_fmu
from harness.experiments.registry import ISO_SYMBOLS, experiment, iso_key
from harness.metrics.keys import REVERSAL, REVERSAL_SPIKE, SWEEP_ALIASES, with_aliases
from harness.campaigns.tables import json_default, read_rows, save_table
from harness.progress import ProgressCallback
from harness.strict_json import strict
from harness.units import ARCSEC_PER_RAD

def step_response(master, config, amplitude: float, duration: float) -> dict:
    """Position step of ``amplitude`` [rad] at t = 0; overshoot, rise and settling of the table, arcsec."""
    from harness.servo.loop import run_loop
    from harness.metrics.tracking import step_metrics

    stop = round(math.ceil(duration / config.step) * config.step, 9)
    record = run_loop(master, config, lambda t: (amplitude, 0.0), stop)
    m = step_metrics(record["time"], record["table.angle"], amplitude)
    tail = record["time"] >= record["time"][-1] - 0.05
    m["final_error_arcsec"] = float(np.mean(amplitude - record["table.angle"][tail]) * ARCSEC_PER_RAD)
    return m


def run_experiment(master, case: Case) -> dict:
    """Run the case's experiment on ``master``; returns its metrics (flat dict of numbers).

    The experiment's ``case_run`` function (:mod:`harness.experiments.registry`) runs it with the
    case's options merged onto their defaults.
    """
    opts = case_options(case)
    return experiment(case.experiment).function("case_run")(master, build_config(case), opts)


def step_case(master, config, opts: dict) -> dict:
    """Sweep case ``step``: :func:`step_response` to ``amplitude_deg`` over ``duration`` [s]."""
    return step_response(master, config, math.radians(opts["amplitude_deg"]), opts["duration"])


def reversal_case(master, config, opts: dict) -> dict:
    """Sweep case ``reversal``: the reversal metrics, with their sweep aliases for this release."""
    from harness.experiments import tracking

    r, _ = tracking.reversal(master, config, opts["kind"], amplitude=math.radians(opts["amplitude_deg"]),
                             frequency=opts["frequency"], cycles=int(opts["cycles"]))
    return with_aliases({key: r[key] for key in REVERSAL}, SWEEP_ALIASES)


def lost_motion_case(master, config, opts: dict) -> dict:
    """Sweep case ``lost-motion``: at ``positions_deg``, ``repeats`` approaches per side."""
    from harness.experiments.positioning import lost_motion

    r, _ = lost_motion(master, config, [math.radians(p) for p in opts["positions_deg"]], repeats=int(opts["repeats"]))
    return _with_status(r, {"lost_motion_arcsec": r["lost_motion_arcsec"]})


def iso230_case(master, config, opts: dict) -> dict:
    """Sweep case ``iso230``: ``n_targets`` rotary targets, ``runs`` runs; the figures as ``iso_<symbol>_arcsec``."""
    from harness.experiments.positioning import iso230_test
    from harness.metrics.iso230 import rotary_targets

    r, _ = iso230_test(master, config, rotary_targets(int(opts["n_targets"])), runs=int(opts["runs"]))
    return _with_status(r, {iso_key(k): r[k] for k in ISO_SYMBOLS})


def rest_case(master, config, opts: dict) -> dict:
    """Sweep case ``rest``: held at ``target_deg``; the limit cycle's amplitude and period."""
    from harness.experiments.tracking import hold_at_rest

    r, _ = hold_at_rest(master, config, math.radians(opts["target_deg"]), settle=opts["settle"],
                        observe=opts["observe"])
    return {"rest_amplitude_arcsec": r["amplitude_arcsec"], "rest_period_s": r["period_s"],
            "limit_cycle": bool(r["limit_cycle"]), "rest_error_arcsec": r["mean_error_arcsec"]}


def tuning_case(master, config, opts: dict) -> dict:
    """Sweep case ``tuning``: abridged ISO cycle + sine reversal + step, and the documented cost."""
    from harness.experiments import positioning as ex
    from harness.experiments import tracking

    st = step_response(master, config, math.radians(opts["step_amplitude_deg"]), 0.4)
    rev, _ = tracking.reversal(master, config, "sine", cycles=int(opts["sine_cycles"]))
    iso, _ = ex.iso230_test(master, config, abridged_targets(int(opts["n_targets"])), runs=int(opts["runs"]))
    cost = tuning_cost(iso["A"], rev[REVERSAL_SPIKE], st["settling_time_s"])
    return _with_status(iso, {"iso_A_arcsec": iso["A"], "iso_B_arcsec": iso["B"], REVERSAL_SPIKE: rev[REVERSAL_SPIKE],
                              "spike_arcsec": rev[REVERSAL_SPIKE], "settling_time_s": st["settling_time_s"],
                              "overshoot_percent": st["overshoot_percent"], "cost": cost})


#: Statuses of a case that ran to its end (``--resume`` keeps them; a jam or a divergence is the plant's answer).
RAN = ("ok", "jammed", "diverged")
#: Key of the status that :func:`run_experiment` hands :func:`run_case` beside the metrics.
_STATUS = "_status"


def _with_status(result: dict, metrics: dict) -> dict:
    """``metrics`` with the positioning run's status (``"jammed"`` when the table never reached a target)."""
    return {**metrics, _STATUS: result.get("status", "ok")}


def abridged_targets(n: int) -> np.ndarray:
    """``n`` targets spread over the ISO 230-2 rotary targets (for tuning; ISO itself needs >= 8)."""
    from harness.metrics.iso230 import rotary_targets

    if n < 1:
        raise ValueError("n_targets must be >= 1")
    full = rotary_targets(max(8, n))
    return full[np.unique(np.round(np.linspace(0, len(full) - 1, n)).astype(int))]


def run_case(case: Case, master) -> dict:
    """One row: inputs, metrics, run time, status.  Never raises for a bad case."""
    row = case.inputs()
    t0 = time.perf_counter()
    s0 = master.total_step_seconds if master is not None else 0.0
    try:
        if master is None:
            raise RuntimeError(load_error() or "no FMU instance on this worker")
        metrics = run_experiment(master, case)
        status = metrics.pop(_STATUS, "ok")
        for k, v in metrics.items():
            # a jammed run's figures are not measurements: null under their keys, kept under raw.<key>
            row[f"m.{k}"] = v if status == "ok" or isinstance(v, bool) else None
            if status != "ok":
                row[f"raw.{k}"] = v
        row["status"] = status
    except Exception as exc:  # noqa: BLE001 - a failed case is a row, not the end of the sweep
        from harness.experiments.matrix import DIVERGED, diverged

        row["status"] = DIVERGED if diverged(exc) else \
            "error: " + " ".join(f"{type(exc).__name__}: {exc}".split())[:500]
        if row["status"] == DIVERGED:
            row["status_reason"] = " ".join(str(exc).split())[:500]
    row["runtime_s"] = time.perf_counter() - t0
    row["dostep_s"] = (master.total_step_seconds - s0) if master is not None else 0.0
    row["worker"] = os.getpid()
    return row


def case_task(case_d: dict, master) -> dict:
    """Backend task: run the case given as a dict (:meth:`Case.to_dict`) on the worker's master."""
    return run_case(Case.from_dict(case_d), master)


def prepare_designs(cases: list[Case]) -> dict:
    """Compute, once in this process, the gain designs the cases need; returns them for the workers.

    A case whose configuration fails is skipped here (its worker reports the error as its row).
    """
    from harness.servo.drives import known_designs

    seen = set()
    for c in cases:
        k = (c.drive, c.loop, c.controller, json.dumps(dict(c.params), sort_keys=True), c.step, c.law)
        if k in seen:
            continue
        seen.add(k)
        try:
            build_config(c)
        except Exception:  # noqa: BLE001
            pass
    return known_designs()


# --------------------------------------------------------------------------- the sweep
def run_sweep(cases: list[Case], fmu: str | Path, backend=None, out: str | Path | None = None,
              resume: bool = False, progress: ProgressCallback | None = None):
    """Run ``cases`` on ``backend`` (default: :class:`LocalBackend` with one process); return the DataFrame.

    Rows come in the order of ``cases``.  With ``out``, rows stream to
    ``out/sweep.jsonl`` as they finish and the table is saved as CSV (and
    Parquet when pyarrow is installed); ``resume`` keeps the rows of cases
    that finished ok in the jsonl and runs only the others (failed cases again).
    """
    import pandas as pd

    fmu = require_fmu(fmu).resolve()
    backend = backend or LocalBackend(1)
    keys = [c.key for c in cases]
    if len(set(keys)) != len(keys):
        dup = sorted({k for k in keys if keys.count(k) > 1})
        raise ValueError(f"duplicate cases in the sweep (keys {', '.join(dup)})")
    done: dict = {}
    sink = None
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        jsonl = out / "sweep.jsonl"
        if not resume and jsonl.is_file() and jsonl.stat().st_size > 0:
            raise FileExistsError(f"{jsonl} holds the rows of an earlier sweep; continue it with --resume "
                                  "(resume=True) or choose another output folder")
        if resume:
            done = {r["case"]: r for r in read_rows(jsonl) if r.get("case") in set(keys) and r.get("status") in RAN}
        sink = open(jsonl, "a" if resume else "w")
        if resume and sink.tell() > 0 and not jsonl.read_bytes().endswith(b"\n"):
            sink.write("\n")  # end a line torn by a killed sweep, so the next row starts its own
    todo = [c for c in cases if c.key not in done]
    failed = 0
    interrupted = False
    try:
        designs = prepare_designs(todo) if getattr(backend, "jobs", 2) != 1 else None
        for row in backend.map(case_task, [c.to_dict() for c in todo], fmu, designs):
            done[row["case"]] = row
            if sink is not None:
                # strict JSON (docs/results.md): NaN and infinities as null, never a bare NaN
                sink.write(json.dumps(strict(row), default=json_default, allow_nan=False) + "\n")
                sink.flush()
            failed += row.get("status") not in ("ok", "jammed")
            if progress is not None:
                progress(len(done) - (len(cases) - len(todo)), len(todo), failed)
    except KeyboardInterrupt:
        interrupted = True  # the backend has stopped its workers; keep what finished
    finally:
        if sink is not None:
            sink.close()
    # after a Ctrl-C, a second one must not lose the table of the finished cases
    with sigint_ignored() if interrupted else contextlib.nullcontext():
        table = pd.DataFrame([done[k] for k in keys if k in done])
        if out is not None and len(table):
            save_table(table, out)
    if interrupted:
        raise SweepInterrupted(_interrupted_text(len(done) - (len(cases) - len(todo)), len(todo), len(table), out))
    return table


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C during :func:`run_sweep`: the finished rows are saved, and the message says how to continue."""


def _interrupted_text(ran: int, todo: int, rows: int, out: Path | None) -> str:
    """One line: how many cases finished, where their table is, and how to continue."""
    text = f"interrupted after {ran} of {todo} cases"
    if out is None:
        return text
    if not rows:
        return text + f"; no case finished, nothing saved in {out}"
    return (text + f"; the partial table of the {rows} finished cases is in {out / 'sweep.csv'}; "
            "rerun the same command with --resume to run only the rest")
