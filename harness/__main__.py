"""Command line: ``python -m harness <experiment> [options]``.

Every experiment writes ``<out>/<experiment>.json`` (metrics and raw data)
and PNG plots to ``--out`` (default ``results/<experiment>/``).  Bad
arguments, a missing or broken FMU and an unwritable output folder give a
one-line message and exit code 2 (``--debug`` shows the traceback).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

DEFAULT_FMU = Path("dist") / "DoubleWormDrive.fmu"


class _Parser(argparse.ArgumentParser):
    """Bad arguments: one line on stderr and exit code 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


class Progress:
    """A one-line text progress bar on stderr with the estimated time remaining."""

    def __init__(self, label: str, enabled: bool = True):
        self.label, self.enabled, self.t0 = label, enabled and sys.stderr.isatty(), time.perf_counter()

    def __call__(self, k: int, n: int) -> None:
        if not self.enabled or n <= 0:
            return
        frac = k / n
        elapsed = time.perf_counter() - self.t0
        eta = elapsed * (1 - frac) / frac if frac > 0 else float("nan")
        bar = "#" * int(30 * frac)
        sys.stderr.write(f"\r{self.label} [{bar:30s}] {100 * frac:5.1f}%  {eta:6.0f} s left")
        if k >= n:
            sys.stderr.write("\n")
        sys.stderr.flush()


def _out_dir(args, name: str) -> Path:
    out = args.out if args.out is not None else Path("results") / name
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise OSError(f"cannot write to output folder {out}: {exc.strerror or exc}") from None
    return out


def _angles(text: str) -> list[float]:
    try:
        return [math.radians(float(v)) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated angles in degrees, got {text!r}") from None


def _write_json(path: Path, payload: dict) -> None:
    path.write_text(json.dumps(payload, indent=2, default=float))


def _cmd_demo(args) -> int:
    from harness.compare import SHORT, compare, format_matrix
    from harness.demo import format_results, run_demo
    from harness.plots import matrix_plot

    out = _out_dir(args, "demo")
    results = run_demo(args.fmu)
    print("Table-load reversal, motors unpowered (the self-locking worms hold):")
    print(format_results(results))
    print("\nShort comparison matrix (closed position loop; arcsec at the table, measured by the table angle;"
          "\nfull matrix with ISO 230-2: python -m harness compare):")
    rows = compare(args.fmu, args.drives, args.loops, SHORT, jobs=args.jobs, progress=Progress("demo matrix"))
    print(format_matrix(rows))
    matrix_plot(rows, out / "demo-matrix.png", "Short comparison matrix (demo)")
    _write_json(out / "demo.json", {"experiment": "demo", "unit": "arcsec", "load_reversal": results,
                                    "matrix": rows})
    print(f"({out / 'demo.json'})")
    return 0


def _closed_loop(args, name: str, run):
    """Shared frame of the closed-loop experiments: output folder, loop configuration, FMU, JSON.

    ``run(master, config, progress)`` returns ``(result, record)``; the JSON
    holds the drive, loop, gains, plant parameters and the result.
    """
    from harness.compare import SERVO
    from harness.drives import make_config
    from harness.master import Master

    out = _out_dir(args, name)
    controller = args.controller or SERVO[args.loop][0]
    config = make_config(args.drive, args.loop, step=SERVO[args.loop][1], controller=controller)
    with Master(args.fmu) as master:
        result, record = run(master, config, Progress(f"{name} {args.drive}/{args.loop}"))
    gains = config.cascade if config.cascade is not None else config.gains
    payload = {"experiment": name, "drive": args.drive, "loop": args.loop, "controller": controller,
               "step_s": config.step, "unit": "arcsec", "gains": dict(vars(gains)), "plant": config.plant, **result}
    return out, payload, result, record


def _cmd_lost_motion(args) -> int:
    from harness.experiments import lost_motion
    from harness.plots import lost_motion_plot

    out, payload, result, _ = _closed_loop(args, "lost-motion", lambda m, c, p: lost_motion(
        m, c, args.positions, repeats=args.repeats, progress=p))
    _write_json(out / "lost-motion.json", payload)
    lost_motion_plot(result, out / "lost-motion.png", f"{args.drive}, {args.loop}-closed loop: "
                                                      f"lost motion {result['lost_motion_arcsec']:.3f} arcsec")
    print(f"{args.drive} {args.loop}-closed: lost motion {result['lost_motion_arcsec']:.3f} arcsec "
          f"({out / 'lost-motion.json'})")
    return 0


def _cmd_iso230(args) -> int:
    from harness.experiments import iso230_test
    from harness.iso230 import rotary_targets
    from harness.plots import iso230_plot

    targets = args.targets if args.targets else rotary_targets(args.n_targets)
    out, payload, result, _ = _closed_loop(args, "iso230", lambda m, c, p: iso230_test(
        m, c, targets, runs=args.runs, progress=p))
    _write_json(out / "iso230.json", payload)
    iso230_plot(result, out / "iso230.png", f"ISO 230-2, {args.drive}, {args.loop}-closed loop")
    print(f"{args.drive} {args.loop}-closed ISO 230-2 [arcsec]: A {result['A']:.3f}  E {result['E']:.3f}  "
          f"M {result['M']:.3f}  R {result['R']:.3f}  B {result['B']:.3f} ({out / 'iso230.json'})")
    return 0


def _cmd_reversal(args) -> int:
    from harness.experiments import ARCSEC, reversal
    from harness.plots import time_plot

    out, payload, result, record = _closed_loop(args, "reversal", lambda m, c, p: reversal(
        m, c, args.kind, amplitude=math.radians(args.amplitude), cycles=args.cycles, progress=p))
    payload.update({"time_s": record["time"].tolist(), "reference_arcsec": (record["reference"] * ARCSEC).tolist(),
                    "table_angle_arcsec": (record["table.angle"] * ARCSEC).tolist()})
    _write_json(out / "reversal.json", payload)
    rec = np.zeros(len(record), dtype=[("time", float), ("tracking error", float)])
    rec["time"] = record["time"]
    rec["tracking error"] = (record["reference"] - record["table.angle"]) * ARCSEC
    time_plot(rec, out / "reversal.png", names=("tracking error",), ylabel="arcsec",
              title=f"{args.kind} reversal, {args.drive}, {args.loop}-closed loop")
    print(f"{args.drive} {args.loop}-closed {args.kind}: spike {result['spike_max_arcsec']:.3f} arcsec, "
          f"delay {result['delay_mean_s'] * 1e3:.1f} ms, RMS {result['rms_error_arcsec']:.3f} arcsec "
          f"({out / 'reversal.json'})")
    return 0


def _cmd_preload(args) -> int:
    from harness.experiments import preload_sweep
    from harness.master import Master
    from harness.plots import preload_plot

    out = _out_dir(args, "preload")
    with Master(args.fmu) as master:
        result = preload_sweep(master, args.preloads, args.steady_load, args.disturbance,
                               frequency=args.frequency, backlash=args.backlash * 1e-6,
                               threshold=args.threshold, progress=Progress("preload sweep"))
    _write_json(out / "preload.json", {"experiment": "preload", **result})
    preload_plot(result, out / "preload.png")
    found = result["smallest_sufficient_preload_N"]
    print(f"load {args.steady_load:g} +- {args.disturbance:g} N.m: smallest sufficient preload "
          f"{'none in the sweep' if found is None else f'{found:g} N'} (analytic {result['analytic_preload_N']:.0f} N) "
          f"({out / 'preload.json'})")
    return 0


def _cmd_compare(args) -> int:
    from harness.compare import FULL, SHORT, compare, format_matrix
    from harness.plots import matrix_plot

    out = _out_dir(args, "compare")
    scope = SHORT if args.short else FULL
    rows = compare(args.fmu, args.drives, args.loops, scope, jobs=args.jobs, progress=Progress("compare"))
    _write_json(out / "compare.json", {"experiment": "compare", "unit": "arcsec", "scope": vars(scope),
                                       "rows": rows})
    (out / "compare.md").write_text(format_matrix(rows, markdown=True) + "\n")
    matrix_plot(rows, out / "compare.png")
    print(format_matrix(rows))
    print(f"({out / 'compare.json'})")
    return 0 if all(r["status"] == "ok" for r in rows) else 1


def _cmd_paper(args) -> int:
    from harness.paper_report import FULL, REDUCED, run

    out = _out_dir(args, "paper")
    summary = run(out, REDUCED if args.reduced else FULL, log=lambda m: print(m, file=sys.stderr))
    print((out / "paper.md").read_text())
    print(f"{len(summary['figures'])} figures, {summary['runtime_s']:.0f} s ({out / 'paper.json'})")
    return 0


def _backend(args):
    from harness.sweep import DaskBackend, LocalBackend

    if getattr(args, "scheduler", None):
        return DaskBackend(args.scheduler)
    return LocalBackend(args.jobs)


def _cmd_sweep(args) -> int:
    from harness.sweep import SweepProgress, load_cases, run_sweep

    cases = load_cases(args.cases)
    out = _out_dir(args, "sweep")
    backend = _backend(args)
    progress = SweepProgress(len(cases))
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


def _params(items) -> dict:
    out = {}
    for text in items or []:
        name, sep, value = text.partition("=")
        if not sep or not name.strip():
            raise ValueError(f"--param expects NAME=VALUE, got {text!r}")
        v = value.strip()
        try:
            out[name.strip()] = float(v) if v.lower() not in ("true", "false") else v.lower() == "true"
        except ValueError:
            out[name.strip()] = v
    return out


def _cmd_tune(args) -> int:
    from harness.plots import limit_cycle_heatmap
    from harness.sweep import SweepProgress
    from harness.tuning import cost_weights, limit_cycle_map, refine_grid, refine_optimize

    out = _out_dir(args, "tune")
    params = _params(args.param)
    options = {"n_targets": args.iso_targets, "runs": args.iso_runs}
    backend = _backend(args)
    summary = {"loop": args.loop, "method": args.method, "params": params, "cost_weights": cost_weights(),
               "tuning_options": options, "drives": {}}
    maps = []
    lines = ["| drive | linear Kp, Ki | linear PM / GM / bandwidth | co-sim runs | best Kp, Ki (margins kept) | "
             "cost at design | best cost | best A / spike / settling | best PM / GM / bandwidth |",
             "|---|---|---|---|---|---|---|---|---|"]
    try:
        for drive in args.drives:
            if args.method == "grid":
                n = len(args.scales) * len(args.ki_scales)
                r = refine_grid(drive, args.loop, args.fmu, args.scales, args.ki_scales, backend,
                                controller=args.controller, params=params, options=options, out=out / drive / "refine",
                                resume=args.resume, progress=SweepProgress(n, f"tune {drive}"))
            else:
                r = refine_optimize(drive, args.loop, args.fmu, args.max_runs, controller=args.controller,
                                    params=params, options=options, progress=SweepProgress(args.max_runs, f"tune {drive}"))
                r["table"].to_csv(out / f"{drive}-nelder-mead.csv", index=False)
            d, best, at = r["design"], r["best"], r["at_design"]
            kp, ki = ("kv", "ki_v") if d["controller"] == "cascade" else ("kp", "ki")
            entry = {"design": d, "runs": r["runs"], "best": best, "at_design": at,
                     "best_ignoring_margins": r.get("best_ignoring_margins"),
                     "rejected_by_margins": r.get("rejected_by_margins", 0)}
            lin = d["linear"]
            if best is not None:
                lines.append(
                    f"| {drive} | {d['gains'][kp]:.4g}, {d['gains'][ki]:.4g} | {lin['pm_deg']:.0f} deg / "
                    f"{lin['gm_dB']:.1f} dB / {lin['bandwidth_rad_s']:.0f} rad/s | {r['runs']} | "
                    f"{best[f'gain.{kp}']:.4g}, {best[f'gain.{ki}']:.4g} | "
                    f"{at['m.cost'] if at and at['status'] == 'ok' else float('nan'):.1f} | {best['m.cost']:.1f} | "
                    f"{best['m.iso_A_arcsec']:.2f} / {best['m.spike_arcsec']:.1f} / {best['m.settling_time_s']:.3f} | "
                    f"{best['lin.pm_deg']:.0f} deg / {best['lin.gm_dB']:.1f} dB / {best['lin.bandwidth_rad_s']:.0f} rad/s |")
                free = r.get("best_ignoring_margins")
                if free is not None and free["case"] != best["case"]:
                    lines.append(f"| {drive}, margins ignored | | | | {free[f'gain.{kp}']:.4g}, {free[f'gain.{ki}']:.4g} | "
                                 f"| {free['m.cost']:.1f} | {free['m.iso_A_arcsec']:.2f} / {free['m.spike_arcsec']:.1f} / "
                                 f"{free['m.settling_time_s']:.3f} | {free['lin.pm_deg']:.0f} deg / "
                                 f"{free['lin.gm_dB']:.1f} dB / {free['lin.bandwidth_rad_s']:.0f} rad/s |")
                if r.get("rejected_by_margins"):
                    lines.append(f"| {drive}: {r['rejected_by_margins']} candidates rejected by the linear margins "
                                 f"without a co-simulation | | | | | | | | |")
            if args.map:
                n = len(args.map_kp) * len(args.map_ki)
                m = limit_cycle_map(drive, args.loop, args.fmu, args.map_kp, args.map_ki, backend,
                                    controller=args.controller, params=params, out=out / drive / "map",
                                    resume=args.resume, progress=SweepProgress(n, f"map {drive}"))
                maps.append(m)
                entry["map"] = m["summary"]
            summary["drives"][drive] = entry
    finally:
        getattr(backend, "close", lambda: None)()
    if maps:
        limit_cycle_heatmap(maps, out / "limit_cycles.png")
        lines += ["", "| drive | grid points | linearly stable | limit cycles (in stable region) | smallest rest "
                  "amplitude, stable region | max bandwidth, stable | max bandwidth, stable, no limit cycle | "
                  "max bandwidth, margins met, no limit cycle |", "|---|---|---|---|---|---|---|---|"]

        def bw(v):
            return "none" if v != v else f"{v:.0f} rad/s"

        for m in maps:
            s = m["summary"]
            lines.append(f"| {m['design']['drive']} | {s['points']} | {s['linearly_stable']} | {s['limit_cycles']} "
                         f"({s['limit_cycles_in_stable_region']}) | {s['min_amplitude_stable_arcsec']:.3g} arcsec | "
                         f"{bw(s['max_bandwidth_stable_rad_s'])} | {bw(s['max_bandwidth_without_limit_cycle_rad_s'])} | "
                         f"{bw(s['max_bandwidth_with_margins_without_limit_cycle_rad_s'])} |")
    _write_json(out / "tune.json", summary)
    (out / "tune.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"({out / 'tune.json'})")
    return 0


def _names(choices):
    def parse(text: str) -> list[str]:
        names = [v.strip() for v in text.split(",") if v.strip()]
        bad = [n for n in names if n not in choices]
        if bad or not names:
            raise argparse.ArgumentTypeError(f"expected names from {', '.join(choices)}, got {text!r}")
        return names
    return parse


def _numbers(text: str) -> list[float]:
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None


def main(argv=None) -> int:
    from harness.drives import DRIVES

    parser = _Parser(prog="python -m harness", description=__doc__.splitlines()[0])
    parser.add_argument("--debug", action="store_true", help="show tracebacks")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def common(p, name):
        p.add_argument("--fmu", type=Path, default=DEFAULT_FMU, help=f"plant FMU (default {DEFAULT_FMU})")
        p.add_argument("--out", type=Path, default=None, help=f"output folder (default results/{name}/)")

    from harness.compare import LOOPS, MATRIX_DRIVES

    def matrix_args(p, default_jobs):
        p.add_argument("--drives", type=_names(list(DRIVES)), default=list(MATRIX_DRIVES),
                       help=f"comma-separated drives (default {','.join(MATRIX_DRIVES)})")
        p.add_argument("--loops", type=_names(list(LOOPS)), default=list(LOOPS), help="semi,full")
        p.add_argument("--jobs", type=int, default=default_jobs, help=f"worker processes (default {default_jobs})")

    demo = sub.add_parser("demo", help="table-load reversal and the short comparison matrix")
    common(demo, "demo")
    matrix_args(demo, 2)
    demo.set_defaults(func=_cmd_demo)

    def drive_args(p):
        p.add_argument("--drive", choices=list(DRIVES), default="double", help="drive configuration")
        p.add_argument("--loop", choices=["semi", "full"], default="semi",
                       help="semi-closed (motor encoder) or fully closed (table encoder)")
        p.add_argument("--controller", choices=["pid", "cascade"], default=None,
                       help="position PID or P-PI cascade (default: PID semi-closed, cascade fully closed)")

    lm = sub.add_parser("lost-motion", help="approach positions from both sides; lost motion in arcsec")
    common(lm, "lost-motion")
    drive_args(lm)
    lm.add_argument("--positions", type=_angles, default=_angles("0,90,200"), help="degrees, comma-separated")
    lm.add_argument("--repeats", type=int, default=3, help="approaches per side and position")
    lm.set_defaults(func=_cmd_lost_motion)

    iso = sub.add_parser("iso230", help="ISO 230-2 bidirectional positioning test of the rotary axis")
    common(iso, "iso230")
    drive_args(iso)
    iso.add_argument("--runs", type=int, default=5, help="runs per direction (ISO: 5)")
    iso.add_argument("--n-targets", type=int, default=9, help="number of targets (>= 8)")
    iso.add_argument("--targets", type=_angles, default=None, help="explicit targets in degrees")
    iso.set_defaults(func=_cmd_iso230)

    rev = sub.add_parser("reversal", help="sine or triangle tracking with reversals: spike, delay, RMS error")
    common(rev, "reversal")
    drive_args(rev)
    rev.add_argument("--kind", choices=["sine", "triangle"], default="sine", help="reference shape")
    rev.add_argument("--amplitude", type=float, default=0.5, help="amplitude [deg]")
    rev.add_argument("--cycles", type=int, default=2, help="number of cycles")
    rev.set_defaults(func=_cmd_reversal)

    pre = sub.add_parser("preload", help="preload sufficiency: lost motion under steady + alternating table load")
    common(pre, "preload")
    pre.add_argument("--preloads", type=_numbers, default=_numbers("500,800,1000,1100,1200,1500,2000"),
                     help="assembly forces [N], comma-separated")
    pre.add_argument("--steady-load", type=float, default=-400.0, help="steady table torque [N.m]")
    pre.add_argument("--disturbance", type=float, default=200.0, help="alternating torque amplitude [N.m]")
    pre.add_argument("--frequency", type=float, default=10.0, help="disturbance frequency [Hz]")
    pre.add_argument("--backlash", type=float, default=10.0, help="gear-mesh half-gap b [um]")
    pre.add_argument("--threshold", type=float, default=0.5, help="lost-motion threshold [arcsec]")
    pre.set_defaults(func=_cmd_preload)

    cmp_ = sub.add_parser("compare", help="comparison matrix: drives x loops, lost motion, reversal, ISO 230-2")
    common(cmp_, "compare")
    matrix_args(cmp_, 1)
    cmp_.add_argument("--short", action="store_true", help="short matrix (the demo's): no ISO 230-2")
    cmp_.set_defaults(func=_cmd_compare)

    swp = sub.add_parser("sweep", help="run the cases of a TOML file (grid or list) locally or on Dask; one table")
    common(swp, "sweep")
    swp.add_argument("cases", type=Path, help="TOML case file ([base], [grid], [[case]])")
    swp.add_argument("--jobs", type=int, default=1, help="local worker processes (default 1)")
    swp.add_argument("--scheduler", default=None, help="Dask scheduler address, e.g. tcp://host:8786")
    swp.add_argument("--resume", action="store_true", help="skip the cases already in <out>/sweep.jsonl")
    swp.set_defaults(func=_cmd_sweep)

    tun = sub.add_parser("tune", help="linear design, co-simulation refinement and the limit-cycle map of the gains")
    common(tun, "tune")
    tun.add_argument("--drives", type=_names(list(DRIVES)), default=["single-b20", "double"],
                     help="comma-separated drives (default single-b20,double)")
    tun.add_argument("--loop", choices=["semi", "full"], default="full", help="loop to tune (default full)")
    tun.add_argument("--controller", choices=["pid", "cascade"], default=None,
                     help="default: PID semi-closed, cascade fully closed")
    tun.add_argument("--method", choices=["grid", "nelder-mead"], default="grid", help="refinement search")
    tun.add_argument("--scales", type=_numbers, default=_numbers("0.5,1,2"), help="Kp scales of the grid")
    tun.add_argument("--ki-scales", type=_numbers, default=_numbers("0.5,1,2"), help="Ki scales of the grid")
    tun.add_argument("--max-runs", type=int, default=16, help="co-simulations for nelder-mead")
    tun.add_argument("--iso-targets", type=int, default=3, help="targets of the abridged ISO 230-2 cycle in the cost")
    tun.add_argument("--iso-runs", type=int, default=2, help="runs of the abridged ISO 230-2 cycle (>= 2)")
    tun.add_argument("--map", action="store_true", help="also map limit cycles over (Kp, Ki)")
    tun.add_argument("--map-kp", type=_numbers, default=_numbers("0.5,0.75,1,1.5,2,3"), help="Kp scales of the map")
    tun.add_argument("--map-ki", type=_numbers, default=_numbers("0,0.5,1,2,4,8"), help="Ki scales of the map")
    tun.add_argument("--param", action="append", help="FMU parameter override NAME=VALUE (repeatable)")
    tun.add_argument("--jobs", type=int, default=1, help="local worker processes (default 1)")
    tun.add_argument("--scheduler", default=None, help="Dask scheduler address")
    tun.add_argument("--resume", action="store_true", help="skip cases already in the output's sweep.jsonl files")
    tun.set_defaults(func=_cmd_tune)

    pap = sub.add_parser("paper", help="the paper's dynamic study regenerated, with Floquet, Lyapunov and rattle analysis")
    pap.add_argument("--out", type=Path, default=None, help="output folder (default results/paper/)")
    pap.add_argument("--reduced", action="store_true", help="coarse grids (about a minute); the test runs this")
    pap.set_defaults(func=_cmd_paper, fmu=None)

    args = parser.parse_args(argv)
    try:
        if getattr(args, "jobs", 1) < 1:
            raise ValueError("--jobs must be >= 1")
        if getattr(args, "repeats", 1) < 1 or getattr(args, "runs", 2) < 2 or getattr(args, "cycles", 1) < 1:
            raise ValueError("--repeats and --cycles must be >= 1 and --runs >= 2")
        if args.command == "tune" and (min(args.scales + args.ki_scales) <= 0 or min(args.map_kp) <= 0
                                       or min(args.map_ki) < 0 or args.max_runs < 3
                                       or args.iso_targets < 1 or args.iso_runs < 2):
            raise ValueError("gain scales must be positive (map Ki scales >= 0), --max-runs >= 3, "
                             "--iso-targets >= 1 and --iso-runs >= 2")
        if args.command == "preload" and (not args.preloads or min(args.preloads) < 0 or args.frequency <= 0):
            raise ValueError("--preloads must be non-negative forces and --frequency positive")
        if args.fmu is not None and not args.fmu.is_file():
            raise FileNotFoundError(f"FMU not found: {args.fmu} (build it with: python build_fmu.py)")
        return args.func(args)
    except Exception as exc:  # noqa: BLE001 - the CLI reports every failure in one line
        if args.debug:
            raise
        text = " ".join(str(exc).split())
        print(f"python -m harness {args.command}: error: {text}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
