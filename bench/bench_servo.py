"""Real-time factor of the industrial servo's closed loop at its 125 us clock (not a test).

Two paths over the same run (the double drive, semi-closed, a sine of +-0.5 deg at 0.5 Hz, with the
native plant FMU at the experiments' 31.25 us internal step):

* the compiled path (``harness.servo.compiled_servo.run_compiled``: the servo's C twin and the FMU's
  own FMI functions called from C, one Python call per 1 ms IPO period), what every experiment runs;
* its peer, the reference path (fmpy's master and the Python specification, one Python call per
  servo clock), in the same process and run, so that the ratio does not depend on the machine.

Prints the minimum, median and maximum of ``--runs`` repeats of each, the ratio of the medians and
the machine's load before and after.

Usage: python bench/bench_servo.py [--fmu dist/native/DoubleWormDrive.fmu] [--runs 3] [--seconds 4]
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import statistics
import sys
import time
from pathlib import Path

from harness.cosim.master import DEFAULT_FMU, Master
from harness.servo.compiled_servo import run_compiled
from harness.servo.drives import make_config
from harness.servo.loop import _run_industrial
from harness.servo.references import sine_reference


def load() -> str:
    with open("/proc/loadavg") as f:
        return " ".join(f.read().split()[:3])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", type=Path, default=DEFAULT_FMU)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--seconds", type=float, default=4.0, help="simulated seconds per run")
    args = parser.parse_args(argv)
    if not args.fmu.is_file():
        print(f"FMU not found: {args.fmu} (python -m harness build)", file=sys.stderr)
        return 2
    config = make_config("double", "semi")
    ref = sine_reference(math.radians(0.5), 0.5, ramp=2.0)
    print(f"load before: {load()}")
    factors = {}
    with Master(args.fmu) as master:
        for name, run in (("compiled", run_compiled), ("reference", _run_industrial)):
            walls = []
            for _ in range(args.runs):
                t0 = time.perf_counter()
                run(master, dataclasses.replace(config), ref, args.seconds, None, None)
                walls.append(time.perf_counter() - t0)
            rtf = sorted(args.seconds / w for w in walls)
            factors[name] = statistics.median(rtf)
            print(f"{name:9s} real-time factor at {config.step * 1e6:g} us: min {rtf[0]:.1f}  "
                  f"median {statistics.median(rtf):.1f}  max {rtf[-1]:.1f}")
    print(f"compiled / reference (medians): {factors['compiled'] / factors['reference']:.1f}")
    print(f"load after: {load()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
