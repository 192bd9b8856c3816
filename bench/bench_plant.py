"""Benchmark of the plant: real-time factor and cost against scipy at equal accuracy.

Prints ratios measured in one run (not a test; numbers vary by machine):

1. Real-time factor of DoubleWormDrive.fmu stepped by fmpy at a 1 ms
   communication step, for both presets and both drive modes
   (simulated seconds per wall-clock second; > 1 is faster than real time).
2. The paper-reduction case of tests/double_worm_drive/test_paper_configuration.py:
   wall time of the model's fixed-step RK4 (default step rule) against scipy
   ``solve_ivp`` RK45 and LSODA on the *same* model right-hand side, with
   their tolerances tightened until they reach the RK4 result's accuracy
   (max |x - x_ref| / max |x_ref| against a DOP853 rtol 1e-12 reference of
   eq. (10)).  Ratios are scipy time / RK4 time.

Usage: python bench/bench_plant.py [--fmu dist/DoubleWormDrive.fmu]
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp


from harness.cosim.master import DEFAULT_FMU, Master
from double_worm_drive.paper_configuration import PAPER_CONFIG, start, x_dimensionless
from double_worm_drive.model import DriveModel


def real_time_factors(fmu: Path, sim_time: float = 0.2) -> None:
    print(f"1. real-time factor, fmpy FMU2Slave, 1 ms communication step, {sim_time} s simulated")
    with Master(fmu) as master:
        for preset in ("paper", "iso6336"):
            for mode in (1, 0):
                params = {"preset": preset, "drive.mode": mode}
                t0 = time.perf_counter()
                master.run(sim_time, 1e-3, lambda t, y: {"motorA.torque": 0.1 * math.sin(20 * t)}, parameters=params)
                wall = time.perf_counter() - t0
                h = DriveModel(params).h
                print(f"   preset={preset:8s} mode={mode}: internal step {h:.3e} s, "
                      f"real-time factor {sim_time / wall:6.3f}")


def reduction_cost() -> None:
    model = DriveModel(PAPER_CONFIG)
    d = start(model)
    w0 = d["omega_0"]
    t_end = 500 / w0
    n = int(math.ceil(t_end / 1e-3))
    t_eval = np.arange(n + 1) * 1e-3
    z, ka, Om, f0, fa = d["zeta"], d["k_a"], d["Omega"], d["f0"], d["f_a"]
    ref = solve_ivp(lambda t, y: [y[1], -2 * z * y[1] - (1 + ka * math.cos(Om * t)) * y[0] + f0
                                  + fa * Om ** 2 * math.sin(Om * t)],
                    (0, t_eval[-1] * w0), [0.5, 0.5], t_eval=t_eval * w0, method="DOP853", rtol=1e-12, atol=1e-12)
    scale = np.max(np.abs(ref.y[0]))
    x0 = model.state

    t0 = time.perf_counter()
    xs = [x_dimensionless(model)]
    for _ in range(n):
        model.advance(1e-3)
        xs.append(x_dimensionless(model))
    rk4_time = time.perf_counter() - t0
    rk4_err = np.max(np.abs(np.array(xs) - ref.y[0])) / scale
    print(f"2. paper reduction over tau in [0, 500]: RK4 (h = {model.h:.3e} s) error {rk4_err:.2e}, "
          f"wall {rk4_time * 1e3:.1f} ms")

    def rhs(t, y):
        return model.derivatives(list(y))

    for method in ("RK45", "LSODA"):
        for rtol in (1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10):
            t0 = time.perf_counter()
            sol = solve_ivp(rhs, (0, t_eval[-1]), x0, t_eval=t_eval, method=method, rtol=rtol, atol=1e-14)
            wall = time.perf_counter() - t0
            err = np.max(np.abs(np.array([x_dimensionless(model, s) for s in sol.y.T]) - ref.y[0])) / scale
            if err <= rk4_err:
                break
        print(f"   scipy {method:5s} rtol={rtol:.0e}: error {err:.2e}, wall {wall * 1e3:.1f} ms, "
              f"{sol.nfev} RHS calls -> time ratio {method}/RK4 = {wall / rk4_time:.2f}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", type=Path, default=DEFAULT_FMU)
    args = parser.parse_args(argv)
    if not args.fmu.is_file():
        print(f"FMU not found: {args.fmu} (python -m harness build)", file=sys.stderr)
        return 2
    real_time_factors(args.fmu)
    reduction_cost()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
