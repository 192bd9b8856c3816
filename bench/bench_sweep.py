"""Benchmark of sweeps: cases per second serial vs 2 local workers, and the per-case overhead.

Prints figures measured in one run (not a test; numbers vary by machine):

1. A fixed 32-case sweep: a 1 s position step of the conventional drive
   (``single-b0``, semi-closed PID) at 32 proportional gains (``--duration``
   shortens the cases, which raises the share of the fixed per-worker cost).  Run serially
   in this process (one FMU instance, reset between cases), then on
   :class:`harness.cosim.backends.LocalBackend` with 2 spawned workers.  Cases per
   second for each, the speedup and the scaling efficiency (speedup / 2).
2. Where the time goes, from the same runs:
   - per worker, once: process start (spawn, import), FMU extraction and
     instantiation, the gain design;
   - per case: time inside fmi2DoStep against the rest of the case (reset,
     setup, the controller and the experiment's Python).

Usage: python bench/bench_sweep.py [--fmu dist/native/DoubleWormDrive.fmu] [--cases 32] [--duration 1.0]
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np


from harness.cosim.backends import LocalBackend, worker_master
from harness.campaigns.cases import grid
from harness.campaigns.runner import run_sweep
from harness.cosim.master import DEFAULT_FMU


def _cases(n: int, duration: float = 1.0):
    return grid({"drive": "single-b0", "loop": "semi", "controller": "pid", "experiment": "step",
                 "options": {"duration": duration}},
                **{"gains.kp": list(np.geomspace(150.0, 600.0, n))})


def _startup(fmu: Path) -> dict:
    """One spawned worker's fixed costs: process start with imports, FMU extraction + instantiation, design."""
    import multiprocessing

    ctx = multiprocessing.get_context("spawn")
    t0 = time.perf_counter()
    with ctx.Pool(1) as pool:
        t_proc = pool.apply(time.perf_counter) - t0  # spawned and ready (no harness import yet)
        t_import = pool.apply(_import_harness)
        t_fmu = pool.apply(_instantiate, (str(fmu),))
        t_design = pool.apply(_design)
    return {"process_start_s": t_proc, "import_s": t_import, "fmu_extract_instantiate_s": t_fmu, "design_s": t_design}


def _import_harness() -> float:
    t = time.perf_counter()
    import harness.campaigns.runner  # noqa: F401
    import harness.servo.drives  # noqa: F401

    return time.perf_counter() - t


def _instantiate(fmu: str) -> float:
    t = time.perf_counter()
    worker_master(fmu)
    return time.perf_counter() - t


def _design() -> float:
    from harness.campaigns.runner import build_config

    t = time.perf_counter()
    build_config(_cases(1)[0])
    return time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmu", type=Path, default=DEFAULT_FMU)
    ap.add_argument("--cases", type=int, default=32)
    ap.add_argument("--duration", type=float, default=1.0, help="simulated seconds per case")
    args = ap.parse_args()
    cases = _cases(args.cases, args.duration)

    print(f"1. {len(cases)}-case sweep ({args.duration} s step of single-b0, semi-closed PID, {len(cases)} gains)")
    t0 = time.perf_counter()
    serial = run_sweep(cases, args.fmu, LocalBackend(1))
    t_serial = time.perf_counter() - t0
    t0 = time.perf_counter()
    pooled = run_sweep(cases, args.fmu, LocalBackend(2))
    t_pool = time.perf_counter() - t0
    assert (serial["status"] == "ok").all() and (pooled["status"] == "ok").all()
    speedup = t_serial / t_pool
    print(f"   serial, this process:   {t_serial:6.1f} s  {len(cases) / t_serial:5.2f} cases/s")
    print(f"   LocalBackend(2):        {t_pool:6.1f} s  {len(cases) / t_pool:5.2f} cases/s")
    print(f"   speedup {speedup:.2f}, scaling efficiency {speedup / 2:.2f} (target >= 0.8)")

    print("2. where the time goes")
    s = _startup(args.fmu)
    for k, v in s.items():
        print(f"   per worker, once: {k:28s} {v:6.3f} s")
    for name, table in (("serial", serial), ("2 workers", pooled)):
        run, step = table["runtime_s"].mean(), table["dostep_s"].mean()
        print(f"   per case ({name:9s}): {run:.3f} s, of which fmi2DoStep {step:.3f} s ({100 * step / run:.0f} %), "
              f"outside the FMU {run - step:.3f} s")


if __name__ == "__main__":
    main()
