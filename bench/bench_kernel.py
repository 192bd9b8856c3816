"""Benchmark of the compiled plant kernel against the pure-Python RK4 step (not a test; numbers vary by machine).

For the default iso6336 double drive, the iso6336 single drive and the paper
preset in both modes, prints in one run:

1. microseconds per internal RK4 step (RK4 + friction return mapping) of the
   pure-Python path (``integrator.step_once``) and of the compiled kernel
   (many steps inside one C call), and their ratio;
2. microseconds per 1 ms communication step, ``integrator.advance`` against
   ``CompiledStepper.advance`` (one C call, ctypes overhead included).

Each figure is the minimum over several repeats (time.perf_counter).  The
kernel is compiled into a temporary directory first.

Usage: python bench/bench_kernel.py [--repeats 5]
"""
from __future__ import annotations

import argparse
import math
import os
import tempfile
import time
from pathlib import Path

from double_worm_drive import integrator
from double_worm_drive.compiled import CompiledStepper, load_kernel
from harness.fmu_build.toolchain import build_kernel
from double_worm_drive.model import DriveModel

CASES = (
    ("iso6336 double (default)", {}),
    ("iso6336 single", {"drive.mode": 0}),
    ("paper double", {"preset": "paper"}),
    ("paper single", {"preset": "paper", "drive.mode": 0}),
)
INPUTS = (2.0, 1.5, -200.0)  # motor A, motor B, table load [N.m]: the drive moves, friction slips
COMM_STEP = 1e-3


def best_of(repeats: int, run) -> float:
    """Minimum wall time [s] of ``run()`` over ``repeats`` calls."""
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        run()
        best = min(best, time.perf_counter() - t0)
    return best


def bench_case(stepper_library, params: dict, repeats: int) -> dict:
    model = DriveModel(params)
    k, h = model.constants, model.h
    x0, slip0 = model.state, model.get_state()["slip"]
    stepper = CompiledStepper(stepper_library, k)
    assert integrator.substeps(h, COMM_STEP)[1] == h, "the benchmark needs 1 ms to be a multiple of h"
    n = max(200, round(0.02 / h))  # the same 20 ms of simulated time on both paths

    def python_steps():
        x, slip = x0, slip0
        for _ in range(n):
            x, slip = integrator.step_once(k, x, slip, INPUTS, h)

    def compiled_steps():  # all n steps in one C call
        stepper.advance(x0, slip0, INPUTS, h, n * h, model.omega_max)

    n_comm = 20

    def python_comm():
        x, slip = x0, slip0
        for _ in range(n_comm):
            x, slip = integrator.advance(k, x, slip, INPUTS, h, COMM_STEP, model.omega_max)

    def compiled_comm():
        x, slip = x0, slip0
        for _ in range(n_comm):
            x, slip = stepper.advance(x, slip, INPUTS, h, COMM_STEP, model.omega_max)

    return {
        "h": h, "substeps": integrator.substeps(h, COMM_STEP)[0],
        "py_step": best_of(repeats, python_steps) / n, "c_step": best_of(20 * repeats, compiled_steps) / n,
        "py_comm": best_of(repeats, python_comm) / n_comm,
        "c_comm": best_of(20 * repeats, compiled_comm) / n_comm,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        library = load_kernel(build_kernel(Path(tmp)))
        print(f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
        print(f"{'case':26s} {'h [s]':>10s} {'n/ms':>5s} | {'Python us/step':>14s} {'C us/step':>10s} "
              f"{'ratio':>7s} | {'Python us/ms':>12s} {'C us/ms':>8s} {'ratio':>7s}")
        for name, params in CASES:
            r = bench_case(library, params, args.repeats)
            print(f"{name:26s} {r['h']:10.3e} {r['substeps']:5d} | {r['py_step'] * 1e6:14.2f} "
                  f"{r['c_step'] * 1e6:10.3f} {r['py_step'] / r['c_step']:7.1f} | {r['py_comm'] * 1e6:12.1f} "
                  f"{r['c_comm'] * 1e6:8.2f} {r['py_comm'] / r['c_comm']:7.1f}")
        print(f"load average after:  {' '.join(f'{v:.2f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
