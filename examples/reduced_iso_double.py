"""The double drive's reversal value without stick-slip: the reduced ISO 230-2 test of docs/results.md.

Three targets (0, 1.3, 2.9 deg), 2 runs per direction, 0.5 deg overrun, the worms' static friction
equal to their sliding friction (mu_s = mu = 0.06), semi-closed; once with the table's friction
and once without, on the 1 kHz PID baseline (the servo of
tests/harness/servo/test_claim_double_drive.py) and on the industrial servo.  Prints ISO B and the
per-target B_i [arcsec].

Usage: python examples/reduced_iso_double.py [--fmu dist/native/DoubleWormDrive.fmu]
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from harness.cosim.master import DEFAULT_FMU, Master
from harness.experiments.positioning import iso230_test
from harness.servo.drives import make_config

NO_STRIBECK = {"worm.staticFrictionCoefficient": 0.06}
CASES = {"table friction on": NO_STRIBECK,
         "table friction off": {**NO_STRIBECK, "table.coulombTorque": 0.0, "table.staticTorque": 0.0}}
TARGETS = np.radians([0.0, 1.3, 2.9])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", type=Path, default=DEFAULT_FMU)
    args = parser.parse_args(argv)
    print("| case | servo | B | B_i |\n|---|---|---|---|")
    with Master(args.fmu) as master:
        for case, overrides in CASES.items():
            for controller in ("pid", "industrial"):
                config = make_config("double", "semi", overrides, controller=controller)
                result, _record = iso230_test(master, config, TARGETS, runs=2, overrun=math.radians(0.5))
                b_i = result["B_i"]
                print(f"| {case} | {controller} | {result['B']:.3f} | {min(b_i):+.3f} ... {max(b_i):+.3f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
