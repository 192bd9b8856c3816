"""Parameter sweeps: many closed-loop co-simulations, one table.

A :class:`Case` names a drive, a loop, a controller, gain overrides, FMU
parameter overrides, a torque-distribution law and an experiment with its
options.  :func:`run_sweep` runs a list of cases on a backend and returns a
pandas DataFrame with one row per case: the case key, its inputs, its metrics,
its run time (total and inside fmi2DoStep) and a status (``ok`` or
``error: <message>``).  A failing case is a row; it never stops the sweep.

Backends:

* :class:`LocalBackend` (default): ``jobs`` spawned worker processes; each
  loads the FMU once and reuses its instance for every case it runs
  (``fmi2Reset`` between cases, in :class:`harness.master.Master`).
* :class:`DaskBackend`: a ``dask.distributed`` client (or a scheduler
  address).  The FMU's bytes are scattered to every worker once; each worker
  process writes them to a temporary file and keeps one instance, as above.

Results stream to ``<out>/sweep.jsonl`` as cases finish; ``resume=True``
skips the cases that finished ``ok`` in that file (failed ones run again).  At the end the table is written as
``sweep.csv`` and, if pyarrow is installed, ``sweep.parquet``.
"""
from __future__ import annotations

import atexit
import dataclasses
import hashlib
import itertools
import json
import math
import os
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Mapping

import numpy as np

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
#: Weights of the tuning cost J = A + W_SPIKE * spike + W_SETTLE * settling (arcsec, arcsec, s).
W_SPIKE = 0.5
W_SETTLE = 100.0
#: Columns that differ between runs of the same case (wall times, worker identity).
RUNTIME_COLUMNS = ("runtime_s", "dostep_s", "worker")


@dataclass(frozen=True)
class Case:
    """One co-simulation: drive, loop, controller, gains, plant parameters, torque law, experiment."""

    drive: str = "double"
    loop: str = "semi"
    experiment: str = "step"
    controller: str | None = None  #: "pid" or "cascade"; default: PID semi-closed, cascade fully closed
    gains: Mapping = field(default_factory=dict)  #: overrides of the designed gains (kp, ki, kd, tf | kv, kp_v, ki_v)
    params: Mapping = field(default_factory=dict)  #: FMU parameter overrides
    law: str | None = None  #: torque-distribution law name (harness.drives.LAWS); default: the drive's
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
               "controller": self.controller or _default_controller(self.loop), "law": self.law or "",
               "step_s": self.step}
        row.update({f"gain.{k}": v for k, v in sorted(self.gains.items())})
        row.update({f"param.{k}": v for k, v in sorted(self.params.items())})
        row.update({f"opt.{k}": (json.dumps(v) if isinstance(v, (list, tuple)) else v)
                    for k, v in sorted(self.options.items())})
        return row


def _default_controller(loop: str) -> str:
    return "cascade" if loop == "full" else "pid"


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


# --------------------------------------------------------------------------- running one case
def build_config(case: Case):
    """The :class:`harness.loop.LoopConfig` of a case: designed gains with the case's overrides applied."""
    from harness.drives import make_config

    controller = case.controller or _default_controller(case.loop)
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


def step_response(master, config, amplitude: float, duration: float) -> dict:
    """Position step of ``amplitude`` [rad] at t = 0; overshoot, rise and settling of the table, arcsec."""
    from harness.experiments import ARCSEC
    from harness.loop import run_loop
    from harness.metrics import step_metrics

    stop = round(math.ceil(duration / config.step) * config.step, 9)
    record = run_loop(master, config, lambda t: (amplitude, 0.0), stop)
    m = step_metrics(record["time"], record["table.angle"], amplitude)
    tail = record["time"] >= record["time"][-1] - 0.05
    m["final_error_arcsec"] = float(np.mean(amplitude - record["table.angle"][tail]) * ARCSEC)
    return m


def run_experiment(master, case: Case) -> dict:
    """Run the case's experiment on ``master``; returns its metrics (flat dict of numbers)."""
    from harness import experiments as ex

    opts = _options(case)
    config = build_config(case)
    rad = math.radians
    e = case.experiment
    if e == "step":
        return step_response(master, config, rad(opts["amplitude_deg"]), opts["duration"])
    if e == "reversal":
        r, _ = ex.reversal(master, config, opts["kind"], amplitude=rad(opts["amplitude_deg"]),
                           frequency=opts["frequency"], cycles=int(opts["cycles"]))
        return {"spike_arcsec": r["spike_max_arcsec"], "delay_s": r["delay_mean_s"], "rms_arcsec": r["rms_error_arcsec"]}
    if e == "lost-motion":
        r, _ = ex.lost_motion(master, config, [rad(p) for p in opts["positions_deg"]], repeats=int(opts["repeats"]))
        return {"lost_motion_arcsec": r["lost_motion_arcsec"]}
    if e == "iso230":
        from harness.iso230 import rotary_targets

        r, _ = ex.iso230_test(master, config, rotary_targets(int(opts["n_targets"])), runs=int(opts["runs"]))
        return {f"iso_{k}_arcsec": r[k] for k in ("A", "B", "R", "E", "M")}
    if e == "rest":
        r, _ = ex.hold_at_rest(master, config, rad(opts["target_deg"]), settle=opts["settle"], observe=opts["observe"])
        return {"rest_amplitude_arcsec": r["amplitude_arcsec"], "rest_period_s": r["period_s"],
                "limit_cycle": bool(r["limit_cycle"]), "rest_error_arcsec": r["mean_error_arcsec"]}
    # tuning: abridged ISO cycle + sine reversal + step, and the documented cost
    st = step_response(master, config, rad(opts["step_amplitude_deg"]), 0.4)
    rev, _ = ex.reversal(master, config, "sine", cycles=int(opts["sine_cycles"]))
    iso, _ = ex.iso230_test(master, config, abridged_targets(int(opts["n_targets"])), runs=int(opts["runs"]))
    settle = st["settling_time_s"] if math.isfinite(st["settling_time_s"]) else 1.0
    cost = iso["A"] + W_SPIKE * rev["spike_max_arcsec"] + W_SETTLE * settle
    return {"iso_A_arcsec": iso["A"], "iso_B_arcsec": iso["B"], "spike_arcsec": rev["spike_max_arcsec"],
            "settling_time_s": st["settling_time_s"], "overshoot_percent": st["overshoot_percent"], "cost": cost}


def abridged_targets(n: int) -> np.ndarray:
    """``n`` targets spread over the ISO 230-2 rotary targets (for tuning; ISO itself needs >= 8)."""
    from harness.iso230 import rotary_targets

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
            raise RuntimeError("no FMU instance on this worker")
        for k, v in run_experiment(master, case).items():
            row[f"m.{k}"] = v
        row["status"] = "ok"
    except Exception as exc:  # noqa: BLE001 - a failed case is a row, not the end of the sweep
        row["status"] = "error: " + " ".join(f"{type(exc).__name__}: {exc}".split())[:500]
    row["runtime_s"] = time.perf_counter() - t0
    row["dostep_s"] = (master.total_step_seconds - s0) if master is not None else 0.0
    row["worker"] = os.getpid()
    return row


# --------------------------------------------------------------------------- worker state
_WORKER: dict = {}
_LOCK = threading.Lock()


def _worker_master(fmu_path: str):
    """This thread's Master for ``fmu_path``, created on first use and reused (reset) afterwards.

    Keyed by thread as well as path, so a Dask worker with several threads
    gives each thread its own FMU instance.
    """
    key = (fmu_path, threading.get_ident())
    m = _WORKER.get(key)
    if m is None:
        from harness.master import Master

        m = Master(fmu_path, instance_name=f"sweep-{os.getpid()}-{len(_WORKER)}")
        _WORKER[key] = m
        atexit.register(m.close)
    return m


def prepare_designs(cases: list[Case]) -> dict:
    """Compute, once in this process, the gain designs the cases need; returns them for the workers.

    A case whose configuration fails is skipped here (its worker reports the error as its row).
    """
    from harness.drives import known_designs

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


def _init_local(fmu_path: str, designs: dict | None = None) -> None:
    from harness.drives import seed_designs

    seed_designs(designs or {})
    try:
        _worker_master(fmu_path)
    except Exception as exc:  # noqa: BLE001 - reported per case by _local_case
        _WORKER["init_error"] = f"{type(exc).__name__}: {exc}"


def _local_case(args) -> dict:
    case_d, fmu_path = args
    case = Case.from_dict(case_d)
    try:
        master = _worker_master(fmu_path)
    except Exception as exc:  # noqa: BLE001
        row = case.inputs()
        row.update({"status": "error: " + " ".join(f"cannot load FMU: {type(exc).__name__}: {exc}".split()),
                    "runtime_s": 0.0, "dostep_s": 0.0, "worker": os.getpid()})
        return row
    return run_case(case, master)


def _dask_case(case_d: dict, fmu_bytes: bytes, digest: str, designs: dict) -> dict:
    """Dask task: materialise the scattered FMU once per worker process, then run the case."""
    from harness.drives import seed_designs

    seed_designs(designs)
    with _LOCK:
        path = _WORKER.get(("file", digest))
        if path is None:
            folder = Path(tempfile.mkdtemp(prefix="sweep-fmu-"))
            path = str(folder / f"{digest}.fmu")
            Path(path).write_bytes(fmu_bytes)
            _WORKER[("file", digest)] = path
    return _local_case((case_d, path))


# --------------------------------------------------------------------------- backends
class LocalBackend:
    """``jobs`` spawned processes (1: this process), one reused FMU instance per process."""

    def __init__(self, jobs: int = 1):
        if jobs < 1:
            raise ValueError("jobs must be >= 1")
        self.jobs = jobs
        self.name = f"local x{jobs}"

    def map(self, cases: list[Case], fmu: Path) -> Iterable[dict]:
        args = [(c.to_dict(), str(fmu)) for c in cases]
        if self.jobs == 1:
            for a in args:
                yield _local_case(a)
            return
        import multiprocessing

        designs = prepare_designs(cases)
        pool = multiprocessing.get_context("spawn").Pool(self.jobs, initializer=_init_local,
                                                         initargs=(str(fmu), designs))
        try:
            yield from pool.imap_unordered(_local_case, args)
            pool.close()
        except BaseException:
            pool.terminate()  # an interrupted sweep stops its workers at once; finished rows are on disk
            raise
        finally:
            pool.join()


class DaskBackend:
    """A ``dask.distributed`` client or scheduler address; the FMU's bytes are scattered to the workers."""

    def __init__(self, client_or_address):
        from dask.distributed import Client

        if isinstance(client_or_address, str):
            self.client = Client(client_or_address)
            self._own = True
        else:
            self.client = client_or_address
            self._own = False
        self.name = f"dask {self.client.scheduler.address}"

    def map(self, cases: list[Case], fmu: Path) -> Iterable[dict]:
        from dask.distributed import as_completed

        data = Path(fmu).read_bytes()
        digest = hashlib.sha256(data).hexdigest()[:16]
        shipped = self.client.scatter(data, broadcast=True)
        designs = self.client.scatter(prepare_designs(cases), broadcast=True)
        futures = [self.client.submit(_dask_case, c.to_dict(), shipped, digest, designs, pure=False,
                                      key=f"case-{c.key}-{i}") for i, c in enumerate(cases)]
        try:
            for fut in as_completed(futures):
                yield fut.result()
        except BaseException:
            self.client.cancel(futures)
            raise

    def close(self) -> None:
        if self._own:
            self.client.close()


# --------------------------------------------------------------------------- the sweep
class SweepProgress:
    """Progress on stderr: done / total, failed count, estimated time remaining.

    On a terminal one bar line is redrawn; otherwise (a log file, CI) a
    plain line is written every tenth of the sweep.
    """

    def __init__(self, total: int, label: str = "sweep", stream=None, tty: bool | None = None):
        self.total, self.label, self.t0 = total, label, time.perf_counter()
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty() if tty is None else tty
        self.done = self.failed = 0

    def expect(self, total: int) -> None:
        """Set the number of cases still to run (a resumed sweep runs fewer than it has)."""
        self.total = total

    def __call__(self, row: dict) -> None:
        self.done += 1
        self.failed += not str(row.get("status", "")).startswith("ok")
        frac = self.done / max(self.total, 1)
        elapsed = time.perf_counter() - self.t0
        eta = elapsed * (1 - frac) / frac if frac > 0 else float("nan")
        text = f"{self.done}/{self.total} done, {self.failed} failed, {eta:5.0f} s left"
        if self.tty:
            bar = "#" * int(30 * frac)
            self.stream.write(f"\r{self.label} [{bar:30s}] {text}")
            if self.done >= self.total:
                self.stream.write("\n")
        elif self.done % max(1, self.total // 10) == 0 or self.done == self.total:
            self.stream.write(f"{self.label}: {text}\n")
        self.stream.flush()


def read_rows(path: Path) -> list[dict]:
    """Rows already streamed to a ``sweep.jsonl`` (a torn last line from a killed sweep is ignored)."""
    rows = []
    if path.is_file():
        for line in path.read_text().splitlines():
            try:
                rows.append(json.loads(line))
            except json.JSONDecodeError:
                continue
    return rows


def run_sweep(cases: list[Case], fmu: str | Path, backend=None, out: str | Path | None = None,
              resume: bool = False, progress: Callable[[dict], None] | None = None):
    """Run ``cases`` on ``backend`` (default: :class:`LocalBackend` with one process); return the DataFrame.

    Rows come in the order of ``cases``.  With ``out``, rows stream to
    ``out/sweep.jsonl`` as they finish and the table is saved as CSV (and
    Parquet when pyarrow is installed); ``resume`` keeps the rows of cases
    that finished ok in the jsonl and runs only the others (failed cases again).
    """
    import pandas as pd

    fmu = Path(fmu).resolve()
    if not fmu.is_file():
        raise FileNotFoundError(f"FMU not found: {fmu} (build it with: python build_fmu.py)")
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
        if resume:
            done = {r["case"]: r for r in read_rows(jsonl) if r.get("case") in set(keys) and r.get("status") == "ok"}
        sink = open(jsonl, "a" if resume else "w")
    todo = [c for c in cases if c.key not in done]
    if hasattr(progress, "expect"):
        progress.expect(len(todo))
    try:
        for row in backend.map(todo, fmu):
            done[row["case"]] = row
            if sink is not None:
                sink.write(json.dumps(row, default=_json_default) + "\n")
                sink.flush()
            if progress is not None:
                progress(row)
    finally:
        if sink is not None:
            sink.close()
    table = pd.DataFrame([done[k] for k in keys])
    if out is not None:
        save_table(table, out)
    return table


def save_table(table, out: Path) -> list[Path]:
    """``sweep.csv`` and, when pyarrow is importable, ``sweep.parquet``."""
    paths = [out / "sweep.csv"]
    table.to_csv(paths[0], index=False)
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        return paths
    paths.append(out / "sweep.parquet")
    table.to_parquet(paths[1], index=False)
    return paths


def _json_default(v):
    if isinstance(v, (np.floating, np.integer, np.bool_)):
        return v.item()
    return str(v)


def same_table(a, b) -> bool:
    """True if two sweep tables agree exactly in every column except :data:`RUNTIME_COLUMNS`."""
    cols = [c for c in a.columns if c not in RUNTIME_COLUMNS]
    if sorted(cols) != sorted(c for c in b.columns if c not in RUNTIME_COLUMNS):
        return False
    return a[cols].reset_index(drop=True).equals(b[cols].reset_index(drop=True))
