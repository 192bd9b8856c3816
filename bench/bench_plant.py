"""Benchmark of the plant and the closed loop: compiled against Python, kernel against scipy.

Prints ratios measured in one run (not a test; numbers vary by machine; the
machine's load is printed first, from /proc/loadavg):

1. Plant real-time factor through fmpy at a 1 ms communication step, with the
   compiled and the Python kernel of the same FMU (``solver.kernel``), for both
   presets and both drive modes, at the automatic step rule and at the
   harness's experiment step (``harness.servo.defaults.EXPERIMENT_STEP``).
   Real-time factor = simulated seconds per wall-clock second.
2. Closed-loop real-time factor of the default ``double`` semi-closed loop
   at 1 kHz (``harness.servo.loop.run_loop``: fmpy master, PID, torque law).
3. The compiled kernel against scipy ``solve_ivp`` (RK45, LSODA) at equal
   accuracy on the full double-drive model with friction frozen (no friction
   elements, so the right-hand side is smooth), 20 ms from a disturbed
   assembly state: each solver's error is taken against a DOP853 reference at
   rtol 1e-12, scipy's tolerance is tightened until its error is below the
   kernel's, and the ratio is scipy's wall time over the kernel's.  scipy
   calls the Python right-hand side (``equations.derivatives``).

Usage: python bench/bench_plant.py [--fmu dist/DoubleWormDrive.fmu] [--quick]
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
from double_worm_drive import equations
from double_worm_drive.model import DriveModel
from scipy.integrate import solve_ivp

from harness.cosim.master import DEFAULT_FMU, Master
from harness.servo.defaults import EXPERIMENT_STEP
from harness.servo.drives import make_config
from harness.servo.loop import run_loop
from harness.servo.references import sine_reference


def load() -> str:
    with open("/proc/loadavg") as f:
        return " ".join(f.read().split()[:3])


def _rtf(master: Master, params: dict, sim_time: float, repeats: int = 3) -> float:
    """Best of ``repeats``: simulated seconds per wall second, a small motor torque as input."""
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        master.run(sim_time, 1e-3, lambda t, y: {"motorA.torque": 0.1 * math.sin(20 * t)}, parameters=params)
        best = min(best, time.perf_counter() - t0)
    return sim_time / best


def plant_factors(fmu: Path, quick: bool) -> None:
    print("1. plant real-time factor, fmpy, 1 ms communication step (best of 3)")
    print("   | preset / drive.mode | internal step | compiled | python | compiled / python |")
    with Master(fmu) as master:
        for preset in ("iso6336", "paper"):
            for mode in (1, 0):
                for step_name, h in (("automatic", 0.0), ("experiment", EXPERIMENT_STEP)):
                    params = {"preset": preset, "drive.mode": mode, "solver.internalStep": h}
                    fast = _rtf(master, {**params, "solver.kernel": "compiled"}, 0.5 if quick else 2.0)
                    slow = _rtf(master, {**params, "solver.kernel": "python"}, 0.05 if quick else 0.2)
                    hh = DriveModel(params).h
                    print(f"   | {preset} / {mode} | {step_name} {hh:.3e} s | {fast:7.1f} | {slow:6.3f} | "
                          f"{fast / slow:5.1f} |")


def loop_factor(fmu: Path, quick: bool) -> None:
    config = make_config("double", "semi", controller="pid")  # the fmpy master path; bench_servo.py times the industrial loop
    ref = sine_reference(math.radians(0.5), 0.5)
    sim = 1.0 if quick else 4.0
    with Master(fmu) as master:
        out = {}
        for kernel, t_sim in (("compiled", sim), ("python", 0.2)):
            config.plant["solver.kernel"] = kernel
            best = math.inf
            for _ in range(2):
                t0 = time.perf_counter()
                run_loop(master, config, ref, t_sim)
                best = min(best, time.perf_counter() - t0)
            out[kernel] = (t_sim / best, master.step_seconds / t_sim)
    c, p = out["compiled"], out["python"]
    print(f"2. closed loop 'double' semi-closed, 1 kHz: real-time factor compiled {c[0]:.1f}, python {p[0]:.3f} "
          f"(ratio {c[0] / p[0]:.1f}); fmi2DoStep share of the wall time: compiled "
          f"{c[1] * c[0]:.0%}, python {p[1] * p[0]:.0%}")


def scipy_comparison() -> None:
    frozen = {"worm.frictionCoefficient": 0.0, "worm.staticFrictionCoefficient": 0.0,
              "table.coulombTorque": 0.0, "table.staticTorque": 0.0}
    py = DriveModel({**frozen, "solver.kernel": "python"})
    x0 = py.state
    x0[1] += 0.05  # a table speed kick: every mode rings
    inputs = (0.5, 0.5, -100.0)
    t_end, step = 0.02, 1e-3
    k = py.constants

    def rhs(t, y):
        return equations.derivatives(k, list(y), (0.0, 0.0, 0.0), inputs)

    t_eval = np.arange(1, int(round(t_end / step)) + 1) * step
    ref = solve_ivp(rhs, (0, t_end), x0, t_eval=t_eval, method="DOP853", rtol=1e-12, atol=1e-15).y.T
    scale = np.max(np.abs(ref), axis=0) + 1e-300

    def error(states) -> float:
        return float(np.max(np.abs(np.asarray(states) - ref) / scale))

    try:
        from double_worm_drive.model import bundled_kernel
        library = bundled_kernel()[0]
        if library is None:
            from tempfile import mkdtemp

            from double_worm_drive.compiled import load_kernel
            from harness.fmu_build.toolchain import build_kernel
            library = load_kernel(build_kernel(Path(mkdtemp(prefix="bench-kernel-"))))
    except Exception as exc:  # noqa: BLE001 - a benchmark reports what it could not do
        print(f"3. skipped: no compiled kernel ({exc})")
        return
    best, states = math.inf, None
    for _ in range(5):
        model = DriveModel({**frozen}, kernel=library)
        model.state = x0
        model.set_inputs(*inputs)
        t0 = time.perf_counter()
        rows = []
        for _ in t_eval:
            model.advance(step)
            rows.append(model.state)
        best = min(best, time.perf_counter() - t0)
        states = rows
    kernel_err = error(states)
    print(f"3. full double drive, friction frozen, {t_end * 1e3:.0f} ms restarted every 1 ms as in co-simulation: "
          f"compiled RK4 (h = {model.h:.3e} s) error {kernel_err:.1e}, wall {best * 1e3:.2f} ms")
    for method in ("RK45", "LSODA"):
        for rtol in (1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11):
            t0 = time.perf_counter()
            y, rows, nfev = np.array(x0), [], 0
            for k_step in range(len(t_eval)):
                sol = solve_ivp(rhs, (k_step * step, (k_step + 1) * step), y, method=method, rtol=rtol, atol=1e-14 * scale)
                y, nfev = sol.y[:, -1], nfev + sol.nfev
                rows.append(y)
            wall = time.perf_counter() - t0
            err = error(rows)
            if err <= kernel_err:
                break
        print(f"   scipy {method:5s} rtol={rtol:.0e}: error {err:.1e}, wall {wall * 1e3:.1f} ms, {nfev} RHS calls "
              f"-> scipy / compiled = {wall / best:.0f}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", type=Path, default=DEFAULT_FMU)
    parser.add_argument("--quick", action="store_true", help="shorter runs")
    args = parser.parse_args(argv)
    if not args.fmu.is_file():
        print(f"FMU not found: {args.fmu} (python -m harness build)", file=sys.stderr)
        return 2
    print(f"load average {load()} (before)")
    plant_factors(args.fmu, args.quick)
    loop_factor(args.fmu, args.quick)
    scipy_comparison()
    print(f"load average {load()} (after)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
