"""Benchmark of the native (plain C) plant FMU and SSP against the pythonfmu ones, in one run.

Prints real-time factors (simulated seconds per wall-clock second; best of
``--repeats``) measured in one process, with the machine's load average
(/proc/loadavg) before and after (not a test; numbers vary by machine):

1. Plant through fmpy (``harness.cosim.master.Master``), 1 ms communication
   step, the default iso6336 double drive (``drive.mode`` 1), at the
   automatic step rule and at a 4e-5 s internal step: the native plant and the
   pythonfmu plant with ``solver.kernel = 'compiled'``.  Two figures each: the
   whole run (the fmpy master's Python per step included) and fmi2DoStep alone
   (``Master.step_seconds``, what the FMU itself costs).
2. The closed loop of ``RotaryTableLoop.ssp`` (plant and the industrial servo at its
   125 us clock, ``harness.cosim.build.LOOP_STEP``, sine reference) in
   libcosim (``CosimExecution.from_ssp_file`` and ``simulate_until``), with
   the plant's ``preset`` set to 'paper' and to 'iso6336' through the SSP's
   ``initialValues`` parameter set: the native SSP (native plant and native
   controller) against the pythonfmu SSP (libcosimpy runs in-process, so the
   pythonfmu FMUs need no LD_PRELOAD).

Targets (docs): native plant RTF >= 30 at the automatic step and >= 80 at
4e-5 s; native SSP loop RTF >= 100 (paper) and >= 50 (iso6336).

Usage: python bench/bench_native.py [--sim 2.0] [--loop-sim 5.0] [--repeats 5] [--keep DIR]
"""
from __future__ import annotations

import argparse
import math
import os
import shutil
import sys
import tempfile
import time
import zipfile
from pathlib import Path


def load() -> str:
    with open("/proc/loadavg") as f:
        return " ".join(f.read().split()[:3])


def plant_rtf(fmu: Path, params: dict, sim: float, repeats: int) -> tuple[float, float]:
    """(whole-run RTF, fmi2DoStep-only RTF) of the plant under a small motor torque, best of ``repeats``."""
    from harness.cosim.master import Master

    best_run = best_step = math.inf
    with Master(fmu) as master:
        master.run(0.01, 1e-3, parameters=params)  # warm up (page in the binary)
        for _ in range(repeats):
            t0 = time.perf_counter()
            master.run(sim, 1e-3, lambda t, y: {"motorA.torque": 0.1 * math.sin(20 * t)}, parameters=params)
            best_run = min(best_run, time.perf_counter() - t0)
            best_step = min(best_step, master.step_seconds)
    return sim / best_run, sim / best_step


def loop_rtf(ssp: Path, sim: float, repeats: int) -> tuple[float, float]:
    """(RTF, final table angle [rad]) of the SSP's loop in libcosim at its clock (LOOP_STEP), best of ``repeats``."""
    from harness.cosim.build import LOOP_STEP
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    best, angle = math.inf, math.nan
    work = Path(tempfile.mkdtemp(prefix="bench-ssp-"))
    try:
        with zipfile.ZipFile(ssp) as z:
            z.extractall(work)
        for _ in range(repeats):
            execution = CosimExecution.from_ssp_file(ssp_path=str(work), step_size=round(LOOP_STEP * 1e9))
            observer = CosimObserver.create_last_value()
            execution.add_observer(observer=observer)
            plant = execution.slave_index_from_instance_name("plant")
            ref = {v.name.decode(): v.reference for v in execution.slave_variables(plant)}["table.angle"]
            execution.step()  # initialization outside the timing
            t0 = time.perf_counter()
            if not execution.simulate_until(target_time=round(sim * 1e9)):
                raise RuntimeError(f"libcosim failed on {ssp}")
            best = min(best, time.perf_counter() - t0)
            angle = observer.last_real_values(plant, [ref])[0]
            del execution, observer
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return (sim - 1e-3) / best, angle


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sim", type=float, default=2.0, help="simulated seconds per plant run")
    parser.add_argument("--loop-sim", type=float, default=5.0, help="simulated seconds per SSP run")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--keep", type=Path, help="build the FMUs and SSPs into this folder and keep them")
    args = parser.parse_args(argv)

    from double_worm_drive.model import DriveModel

    from harness.cosim.build import LOOP_STEP, build_controller, build_plant, loop_configuration
    from harness.cosim.native_build import build_native_controller
    from harness.cosim.native_plant import build_native_plant, build_native_ssp

    print(f"load average before: {load()} ({os.cpu_count()} CPUs)")
    out = args.keep or Path(tempfile.mkdtemp(prefix="bench-native-"))
    (out / "native").mkdir(parents=True, exist_ok=True)
    (out / "python").mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    native = {"plant": build_native_plant(out / "native"), "controller": build_native_controller(out / "native")}
    python = {"plant": build_plant(out / "python"), "controller": build_controller(out / "python")}
    ssps = {(kind, preset): build_native_ssp(out / kind, fmus["plant"], fmus["controller"], {"preset": preset},
                                             name=f"RotaryTableLoop-{preset}.ssp")
            for kind, fmus in (("native", native), ("python", python)) for preset in ("paper", "iso6336")}
    print(f"built the FMUs and SSPs in {time.perf_counter() - t0:.1f} s ({out})")

    print(f"\n1. plant real-time factor, fmpy, 1 ms communication step, iso6336 double drive, {args.sim:g} s "
          f"simulated, best of {args.repeats}: whole run (fmi2DoStep alone)")
    print("   | internal step | native | pythonfmu (compiled kernel) | native / pythonfmu |")
    for label, h in (("automatic", 0.0), ("4e-5 s", 4e-5)):
        params = {"solver.internalStep": h}
        hh = DriveModel({**params, "solver.kernel": "python"}).h
        n_run, n_step = plant_rtf(native["plant"], params, args.sim, args.repeats)
        p_run, p_step = plant_rtf(python["plant"], {**params, "solver.kernel": "compiled"}, args.sim, args.repeats)
        print(f"   | {label} ({hh:.3e} s, {round(1e-3 / hh)} per step) | {n_run:6.1f} ({n_step:6.1f}) | "
              f"{p_run:6.1f} ({p_step:6.1f}) | {n_run / p_run:4.2f} ({n_step / p_step:4.2f}) |")
    print("   targets: native >= 30 (automatic), >= 80 (4e-5 s)")

    h_loop = loop_configuration().plant["solver.internalStep"]
    print(f"\n2. SSP closed loop in libcosim, {LOOP_STEP * 1e6:g} us, solver.internalStep {h_loop:g} s, {args.loop_sim:g} s "
          f"simulated, best of {args.repeats}")
    print("   | plant preset | native SSP | pythonfmu SSP | native / pythonfmu | final table angle native, pythonfmu |")
    for preset in ("paper", "iso6336"):
        n_rtf, n_angle = loop_rtf(ssps[("native", preset)], args.loop_sim, args.repeats)
        p_rtf, p_angle = loop_rtf(ssps[("python", preset)], args.loop_sim, args.repeats)
        print(f"   | {preset} | {n_rtf:7.1f} | {p_rtf:6.1f} | {n_rtf / p_rtf:5.2f} | {n_angle:.9f}, {p_angle:.9f} |")

    print(f"\nload average after: {load()}")
    sys.stdout.flush()
    sys.stderr.flush()
    if args.keep is None:
        shutil.rmtree(out, ignore_errors=True)
    os._exit(0)  # pythonfmu 0.7 corrupts the heap at interpreter exit (tests/harness/cosim/test_native_controller.py)


if __name__ == "__main__":
    raise SystemExit(main())
