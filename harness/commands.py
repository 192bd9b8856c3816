"""The CLI's commands: each runs an experiment, writes its JSON and figures, and prints a summary.

:mod:`harness.cli` parses and validates the arguments and calls one of the
``cmd_*`` functions with them; any exception becomes the CLI's one-line
error.  JSON output is strict (:func:`write_json`).
"""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from harness.metrics.keys import REVERSAL_DELAY, REVERSAL_RMS, REVERSAL_SPIKE
from harness.progress import Progress
from harness.servo.defaults import default_controller
from harness.strict_json import strict
from harness.units import ARCSEC_PER_RAD, units_of


#: Where ``build`` writes the FMUs and the SSP, relative to the working directory.
DEFAULT_BUILD_OUT = Path("dist")
#: Version of the JSON layout the commands write (``schema_version``).
SCHEMA_VERSION = 2


def cmd_build(args) -> int:
    """Both sets of FMUs: the pythonfmu ones in ``--out``, the native C ones in ``--out``/native."""
    from harness.cosim.build import build_all
    from harness.cosim.native_plant import build_native_all

    for path in [*build_all(args.out), *build_native_all(args.out / "native")]:
        print(path)
    return 0


def out_dir(args, name: str) -> Path:
    out = args.out if args.out is not None else Path("results") / name
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise OSError(f"cannot write to output folder {out}: {exc.strerror or exc}") from None
    return out


def _missing_root(path: Path) -> Path | None:
    """The outermost folder of ``path`` that does not exist yet (None if ``path`` exists)."""
    root = None
    while not path.exists() and path != path.parent:
        root, path = path, path.parent
    return root


def _remove_new_dirs(out: Path, root: Path | None) -> None:
    """Remove ``out`` and its parents up to ``root`` (the folders :func:`out_dir` created) while they are empty."""
    if root is None:
        return
    path = out
    while True:
        try:
            path.rmdir()
        except OSError:
            return
        if path == root:
            return
        path = path.parent


def write_json(path: Path, payload: dict) -> None:
    """Strict JSON (no NaN or Infinity: null) with the schema version, package version, command line and units.

    ``units`` maps the dotted path of every numeric field to its unit
    (:func:`harness.units.units_of`).  The old top-level ``"unit": "arcsec"``
    of some payloads is a deprecated alias kept for this release.
    """
    from importlib.metadata import PackageNotFoundError, version

    try:
        package_version = version("double-worm-drive")
    except PackageNotFoundError:
        package_version = None
    head = {"schema_version": SCHEMA_VERSION, "package_version": package_version, "command_line": sys.argv}
    fmu = payload.get("fmu")
    if fmu is not None and Path(fmu).is_file():
        import hashlib

        head["fmu_sha256"] = hashlib.sha256(Path(fmu).read_bytes()).hexdigest()
    document = strict({**head, **payload})
    document["units"] = units_of(document)
    path.write_text(json.dumps(document, indent=2, allow_nan=False))


def cmd_demo(args) -> int:
    from harness.experiments.matrix import SHORT, compare, format_matrix
    from harness.experiments.demo import format_results, run_demo
    from harness.experiments.plots import matrix_plot

    out = out_dir(args, "demo")
    results = run_demo(args.fmu)
    print("Table-load reversal, motors unpowered (the self-locking worms hold):")
    print(format_results(results))
    print("\nShort comparison matrix (closed position loop; arcsec at the table, measured by the table angle;"
          "\nfull matrix with ISO 230-2: python -m harness compare):")
    rows = compare(args.fmu, args.drives, args.loops, SHORT, jobs=args.jobs, progress=Progress("demo matrix"))
    print(format_matrix(rows))
    matrix_plot(rows, out / "demo-matrix.png", "Short comparison matrix (demo)")
    write_json(out / "demo.json", {"experiment": "demo", "fmu": str(args.fmu), "unit": "arcsec", "load_reversal": results,
                                    "matrix": rows})
    print(f"({out / 'demo.json'})")
    return 0


def closed_loop(args, name: str, run):
    """Shared frame of the closed-loop experiments: output folder, loop configuration, FMU, JSON.

    ``run(master, config, progress)`` returns ``(result, record)``; the JSON
    holds the drive, loop, gains, plant parameters and the result.
    """
    from harness.cosim.master import Master
    from harness.experiments.positioning import commission
    from harness.servo.drives import make_config

    controller = default_controller(args.loop, args.controller)
    new = _missing_root(args.out if args.out is not None else Path("results") / name)
    out = out_dir(args, name)  # first: an unwritable folder fails before the seconds of gain design
    try:
        config = make_config(args.drive, args.loop, controller=controller,
                             torque_limit=getattr(args, "torque_limit", 20.0), tension=getattr(args, "tension", 0.0))
    except BaseException:
        _remove_new_dirs(out, new)  # a refused configuration leaves no empty folder
        raise
    with Master(args.fmu) as master:
        config = commission(master, config)
        result, record = run(master, config, Progress(f"{name} {args.drive}/{args.loop}"))
    payload = {"experiment": name, "fmu": str(args.fmu), "drive": args.drive, "loop": args.loop, "controller": controller,
               "step_s": config.step, "unit": "arcsec", "gains": config.settings_report(), "plant": config.plant, **result}
    if config.design is not None:
        from harness.servo.design_cache import summary  # not industrial_design: python-control takes seconds to import

        payload["servo_design"] = summary(config.design)
    return out, payload, result, record


def cmd_lost_motion(args) -> int:
    from harness.experiments.positioning import lost_motion
    from harness.experiments.plots import lost_motion_plot

    out, payload, result, _ = closed_loop(args, "lost-motion", lambda m, c, p: lost_motion(
        m, c, args.positions, repeats=args.repeats, progress=p))
    write_json(out / "lost-motion.json", payload)
    lost_motion_plot(result, out / "lost-motion.png", f"{args.drive}, {args.loop}-closed loop: "
                                                      f"lost motion {result['lost_motion_arcsec']:.3f} arcsec"
                     + (f" ({result['status']}: not a measurement)" if result["status"] != "ok" else ""))
    print(f"{args.drive} {args.loop}-closed: lost motion {result['lost_motion_arcsec']:.3f} arcsec "
          f"({out / 'lost-motion.json'})")
    print_jam(result)
    return 0


def print_jam(result: dict) -> None:
    """A line saying that a positioning run jammed (``status``, :func:`harness.experiments.positioning.run_status`)."""
    if result.get("status", "ok") != "ok":
        print(f"{result['status']}: the table stopped {result['largest_miss_arcsec']:.0f} arcsec from a target, beyond "
              f"the {result['jam_limit_arcsec']:.0f} arcsec final approach; the figures are not positioning errors")


def cmd_iso230(args) -> int:
    from harness.experiments.positioning import iso230_test
    from harness.metrics.iso230 import rotary_targets
    from harness.experiments.plots import iso230_plot

    targets = args.targets if args.targets else rotary_targets(args.n_targets)
    out, payload, result, _ = closed_loop(args, "iso230", lambda m, c, p: iso230_test(
        m, c, targets, runs=args.runs, progress=p))
    write_json(out / "iso230.json", payload)
    iso230_plot(result, out / "iso230.png", f"ISO 230-2, {args.drive}, {args.loop}-closed loop"
                + (f" ({result['status']}: not a measurement)" if result["status"] != "ok" else ""))
    print(f"{args.drive} {args.loop}-closed ISO 230-2 [arcsec]: A {result['A']:.3f}  E {result['E']:.3f}  "
          f"M {result['M']:.3f}  R {result['R']:.3f}  B {result['B']:.3f} ({out / 'iso230.json'})")
    print_jam(result)
    return 0


def cmd_reversal(args) -> int:
    from harness.experiments.tracking import check_reversal_reference, reversal, total_ratio
    from harness.experiments.plots import reversal_plot
    from harness.servo.drives import DRIVES

    # before the gain design and the run: an amplitude the table cannot travel is one line, exit 2
    check_reversal_reference(args.kind, math.radians(args.amplitude),
                             ratio=total_ratio(DRIVES[args.drive][0]) if args.drive in DRIVES else 240.0)

    out, payload, result, record = closed_loop(args, "reversal", lambda m, c, p: reversal(
        m, c, args.kind, amplitude=math.radians(args.amplitude), cycles=args.cycles, band=args.band, progress=p))
    payload.update({"time_s": record["time"].tolist(), "reference_arcsec": (record["reference"] * ARCSEC_PER_RAD).tolist(),
                    "table_angle_arcsec": (record["table.angle"] * ARCSEC_PER_RAD).tolist()})
    write_json(out / "reversal.json", payload)
    reversal_plot(result, record["time"], record["reference"] * ARCSEC_PER_RAD, record["table.angle"] * ARCSEC_PER_RAD,
                  out / "reversal.png", f"{args.kind} reversal, {args.drive}, {args.loop}-closed loop")
    print(f"{args.drive} {args.loop}-closed {args.kind}: spike {result[REVERSAL_SPIKE]:.3f} arcsec, "
          f"delay {result[REVERSAL_DELAY] * 1e3:.1f} ms, RMS {result[REVERSAL_RMS]:.3f} arcsec "
          f"({out / 'reversal.json'})")
    return 0


def cmd_load_reversal(args) -> int:
    from harness.experiments.tracking import load_reversal
    from harness.metrics.keys import LOAD_REVERSAL_PEAK, LOAD_REVERSAL_SETTLED

    out, payload, result, _ = closed_loop(args, "load-reversal", lambda m, c, p: load_reversal(
        m, c, torque=args.torque, progress=p))
    write_json(out / "load-reversal.json", payload)
    print(f"{args.drive} {args.loop}-closed load reversal +-{args.torque:g} N.m: peak {result[LOAD_REVERSAL_PEAK]:.3f} "
          f"arcsec, settled +T - -T {result[LOAD_REVERSAL_SETTLED]:.3f} arcsec ({out / 'load-reversal.json'})")
    return 0


def cmd_preload(args) -> int:
    from harness.experiments.preload import preload_sweep
    from harness.cosim.master import Master
    from harness.experiments.plots import preload_plot

    out = out_dir(args, "preload")
    with Master(args.fmu) as master:
        result = preload_sweep(master, args.preloads, args.steady_load, args.disturbance,
                               frequency=args.frequency, backlash=args.backlash * 1e-6,
                               threshold=args.threshold, progress=Progress("preload sweep"))
    write_json(out / "preload.json", {"experiment": "preload", "fmu": str(args.fmu), **result})
    preload_plot(result, out / "preload.png")
    found = result["smallest_sufficient_preload_N"]
    print(f"load {args.steady_load:g} +- {args.disturbance:g} N.m: smallest sufficient preload "
          f"{'none in the sweep' if found is None else f'{found:g} N'} (analytic {result['analytic_preload_N']:.0f} N) "
          f"({out / 'preload.json'})")
    return 0


def cmd_compare(args) -> int:
    from harness.cosim.backends import LocalBackend
    from harness.experiments.matrix import FULL, SHORT, cells_of, compare, finished, format_matrix
    from harness.experiments.plots import matrix_plot

    out = out_dir(args, "compare")
    scope = SHORT if args.short else FULL
    recorder = RowRecorder(LocalBackend(args.jobs))
    controllers = args.controllers or [None]
    try:
        rows = compare(args.fmu, args.drives, args.loops, scope, progress=Progress("compare"), backend=recorder,
                       controllers=controllers)
    except KeyboardInterrupt:
        cells = cells_of(args.drives, args.loops, controllers)
        done = sorted(recorder.rows, key=lambda r: cells.index((r["drive"], r["loop"], r["requested_controller"])))
        write_compare(args, out, scope, done, interrupted=True)
        raise KeyboardInterrupt(f"interrupted after {len(done)} of {len(cells)} cells; the partial matrix of the "
                                f"finished cells is in {out / 'compare.json'} and compare.md") from None
    write_compare(args, out, scope, rows)
    matrix_plot(rows, out / "compare.png")
    print(format_matrix(rows))
    print(f"({out / 'compare.json'})")
    return 0 if all(finished(r) for r in rows) else 1


class RowRecorder:
    """A campaign backend that keeps every row its inner backend yields: what finished when Ctrl-C stops a run."""

    def __init__(self, backend):
        self.backend, self.rows = backend, []
        self.name, self.jobs = backend.name, getattr(backend, "jobs", None)

    def map(self, fn, payloads, fmu, designs=None):
        """The inner backend's rows, each recorded as it arrives."""
        for row in self.backend.map(fn, payloads, fmu, designs):
            self.rows.append(row)
            yield row


def write_compare(args, out: Path, scope, rows: list[dict], interrupted: bool = False) -> None:
    """``compare.json`` and ``compare.md``; ``interrupted``: only the cells that finished before Ctrl-C."""
    from harness.experiments.matrix import format_matrix

    payload = {"experiment": "compare", "fmu": str(args.fmu), "unit": "arcsec", "scope": vars(scope), "rows": rows}
    if interrupted:
        payload["interrupted"] = True
    write_json(out / "compare.json", payload)
    note = "\n\nInterrupted: only the cells that finished are listed.\n" if interrupted else "\n"
    (out / "compare.md").write_text(format_matrix(rows, markdown=True) + note)


def cmd_paper(args) -> int:
    from harness.paper.report import FULL, REDUCED, run

    out = out_dir(args, "paper")
    summary = run(out, REDUCED if args.reduced else FULL, log=lambda m: print(m, file=sys.stderr))
    print((out / "paper.md").read_text())
    print(f"{len(summary['figures'])} figures, {summary['runtime_s']:.0f} s ({out / 'paper.json'})")
    return 0


def backend_of(args):
    from harness.cosim.backends import DaskBackend, LocalBackend

    if getattr(args, "scheduler", None):
        return DaskBackend(args.scheduler)
    return LocalBackend(args.jobs)


def cmd_sweep(args) -> int:
    from harness.campaigns.cases import load_cases
    from harness.campaigns.runner import run_sweep

    cases = load_cases(args.cases, validate=True)  # the whole file, before anything runs or is written
    out = out_dir(args, "sweep")
    backend = backend_of(args)
    progress = Progress("sweep")
    try:
        table = run_sweep(cases, args.fmu, backend, out=out, resume=args.resume, progress=progress)
    finally:
        getattr(backend, "close", lambda: None)()
    failed = table[table["status"] != "ok"]
    print(f"{len(table)} cases on {backend.name}: {len(table) - len(failed)} ok, {len(failed)} failed; "
          f"{table['runtime_s'].sum():.0f} s of case time ({out / 'sweep.csv'})")
    for _, row in failed.iterrows():
        print(f"  {row['case']}: {row['status']}")
    return 0 if failed.empty else 1


def _tune_interrupted(out: Path, summary: dict, lines: list[str], drive: str, reason: str) -> str:
    """After Ctrl-C: ``tune.json`` and ``tune.md`` of the drives that finished; the one-line message."""
    text = reason or f"interrupted while tuning {drive}"
    if not summary["drives"]:
        return text
    write_json(out / "tune.json", {**summary, "interrupted": True})
    (out / "tune.md").write_text("\n".join(lines) + "\n\nInterrupted: only the drives that finished are listed.\n")
    return f"{text}; {out / 'tune.json'} holds the {len(summary['drives'])} drive(s) that finished"


def cmd_tune_qec(args) -> int:
    """``tune --qec``: the industrial servo's quadrant-error compensation, commissioned and scored."""
    from harness.campaigns.qec import commission_qec, qec_rows
    from harness.servo.defaults import QEC_COMMISSION_AMPLITUDE

    if args.controller is not None:
        raise ValueError("--qec commissions the industrial servo's quadrant-error compensation; "
                         "--controller names a baseline to tune")
    out = out_dir(args, "tune")
    params = dict(args.param or {})
    results, lines = [], []
    for drive in args.drives:
        r = commission_qec(drive, args.loop, args.fmu, args.qec_amplitudes, args.qec_times, QEC_COMMISSION_AMPLITUDE,
                           args.qec_frequency, args.qec_score, params=params,
                           progress=Progress(f"qec {drive}/{args.loop}"))
        results.append(r)
        lines += qec_rows(r) + [""]
    write_json(out / "qec.json", {"experiment": "tune-qec", "fmu": str(args.fmu), "params": params, "drives": results})
    (out / "qec.md").write_text("\n".join(lines))
    print("\n".join(lines))
    print(f"({out / 'qec.json'})")
    return 0


def cmd_tune(args) -> int:
    if args.qec:
        return cmd_tune_qec(args)
    from harness.campaigns.tables import limit_cycle_rows, tuning_header, tuning_rows
    from harness.campaigns.tuning import cost_weights, limit_cycle_map, refine_grid, refine_optimize
    from harness.experiments.plots import limit_cycle_heatmap

    out = out_dir(args, "tune")
    params = dict(args.param or {})
    options = {"n_targets": args.iso_targets, "runs": args.iso_runs}
    backend = backend_of(args)
    summary = {"loop": args.loop, "method": args.method, "params": params, "cost_weights": cost_weights(),
               "tuning_options": options, "drives": {}}
    maps = []
    lines = tuning_header()
    try:
        for drive in args.drives:
            if args.method == "grid":
                r = refine_grid(drive, args.loop, args.fmu, args.scales, args.ki_scales, backend,
                                controller=args.controller, params=params, options=options, out=out / drive / "refine",
                                resume=args.resume, progress=Progress(f"tune {drive}"))
            else:
                r = refine_optimize(drive, args.loop, args.fmu, args.max_runs, controller=args.controller,
                                    params=params, options=options, progress=Progress(f"tune {drive}"))
                r["table"].to_csv(out / f"{drive}-nelder-mead.csv", index=False)
            entry = {"design": r["design"], "runs": r["runs"], "best": r["best"], "at_design": r["at_design"],
                     "best_ignoring_margins": r.get("best_ignoring_margins"),
                     "rejected_by_margins": r.get("rejected_by_margins", 0)}
            lines += tuning_rows(drive, r)
            if args.map:
                m = limit_cycle_map(drive, args.loop, args.fmu, args.map_kp, args.map_ki, backend,
                                    controller=args.controller, params=params, out=out / drive / "map",
                                    resume=args.resume, progress=Progress(f"map {drive}"))
                maps.append(m)
                entry["map"] = m["summary"]
            summary["drives"][drive] = entry
    except KeyboardInterrupt as exc:
        reason = str(exc) if args.method == "grid" else ""  # the grid's sweep says where its rows are
        raise KeyboardInterrupt(_tune_interrupted(out, summary, lines, drive, reason)) from None
    finally:
        getattr(backend, "close", lambda: None)()
    if maps:
        limit_cycle_heatmap(maps, out / "limit_cycles.png")
        lines += [""] + limit_cycle_rows(maps)
    write_json(out / "tune.json", summary)
    (out / "tune.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"({out / 'tune.json'})")
    return 0
