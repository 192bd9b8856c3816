"""Wall time of the user-level jobs: whole CLI processes, start-up included.

Runs each command ``--runs`` times (default 3) and prints the minimum, median
and maximum wall time with the machine's load before and after (not a test;
numbers vary by machine).  The default jobs are the CLI defaults:

* ``reversal`` (double, semi-closed, 2 sine cycles: 4 simulated seconds);
* ``lost-motion`` (3 positions x 3 repeats x 2 sides);
* ``iso230`` (9 targets x 5 runs x 2 directions, about 142 simulated seconds);
* ``compare --jobs 2`` (the full matrix; ``--with-compare``, it takes minutes).

Usage: python bench/bench_jobs.py [--fmu dist/DoubleWormDrive.fmu] [--runs 3] [--with-compare] [--only NAME]
"""
from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from harness.cosim.master import DEFAULT_FMU

JOBS = {
    "reversal": ["reversal"],
    "lost-motion": ["lost-motion"],
    "iso230": ["iso230"],
    "compare": ["compare", "--jobs", "2"],
}


def load() -> str:
    with open("/proc/loadavg") as f:
        return " ".join(f.read().split()[:3])


def time_job(args: list[str], fmu: Path, runs: int) -> list[float]:
    walls = []
    for _ in range(runs):
        with tempfile.TemporaryDirectory(prefix="bench-job-") as out:
            cmd = [sys.executable, "-m", "harness", *args, "--fmu", str(fmu), "--out", out]
            t0 = time.perf_counter()
            done = subprocess.run(cmd, capture_output=True, text=True)
            walls.append(time.perf_counter() - t0)
            if done.returncode not in (0, 1):
                raise RuntimeError(f"{' '.join(cmd)} failed: {done.stderr.strip()[-300:]}")
    return walls


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", type=Path, default=DEFAULT_FMU)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--with-compare", action="store_true", help="also time the full comparison matrix")
    parser.add_argument("--only", choices=list(JOBS), default=None, help="time one job")
    args = parser.parse_args(argv)
    if not args.fmu.is_file():
        print(f"FMU not found: {args.fmu} (python -m harness build)", file=sys.stderr)
        return 2
    names = [args.only] if args.only else [n for n in JOBS if n != "compare" or args.with_compare]
    print(f"load average {load()} (before)")
    print("| job | runs | wall min [s] | median [s] | max [s] |")
    print("|---|---|---|---|---|")
    for name in names:
        runs = 1 if name == "compare" else args.runs
        walls = time_job(JOBS[name], args.fmu, runs)
        print(f"| `{' '.join(JOBS[name])}` | {runs} | {min(walls):.1f} | {statistics.median(walls):.1f} | "
              f"{max(walls):.1f} |", flush=True)
    print(f"load average {load()} (after)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
