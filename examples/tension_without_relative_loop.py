"""Electrical tension in the TE3 sense on the drive without mechanical preload (``ebias-b*``), industrial servo.

The industrial servo's relative-angle loop holds the two worms' relative angle; a tension applied
beside it is what that loop's integrator then cancels.  A TE3 master-slave coupling has no such
loop: the slave follows the master's torque, and the tension preloads the gear electrically.  This
script runs the ISO 230-2 test and the sine reversal of the semi-closed ``ebias-b0`` and
``ebias-b20`` drives with the relative loop switched off, without and with a 3 N.m tension, and
prints ISO A and B, the steady reversal spike and the lost-motion-free load reversal's settled
deviation [arcsec] (docs/servo.md, "Electrical tension").

Usage: python examples/tension_without_relative_loop.py [--fmu dist/native/DoubleWormDrive.fmu]
"""
from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from harness.cosim.master import DEFAULT_FMU, Master
from harness.experiments.positioning import iso230_test
from harness.experiments.tracking import load_reversal, reversal
from harness.metrics.iso230 import rotary_targets
from harness.metrics.keys import LOAD_REVERSAL_SETTLED, REVERSAL_SPIKE
from harness.servo.drives import make_config


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", type=Path, default=DEFAULT_FMU)
    parser.add_argument("--tension", type=float, default=3.0, help="tension [N.m] of the second run")
    args = parser.parse_args(argv)
    print("| drive | tension N.m | ISO A | ISO B | status | reversal spike | load settled |\n|---|---|---|---|---|---|---|")
    with Master(args.fmu) as master:
        for drive in ("ebias-b0", "ebias-b20"):
            for tension in (0.0, args.tension):
                config = make_config(drive, "semi", tension=tension)
                config.servo = dataclasses.replace(config.servo, relative_kv=0.0, relative_kp=0.0, relative_tn=0.0)
                iso, _ = iso230_test(master, config, rotary_targets(9))
                rev, _ = reversal(master, config, "sine")
                load, _ = load_reversal(master, config)
                print(f"| {drive} | {tension:g} | {iso['A']:.2f} | {iso['B']:.2f} | {iso.get('status', 'ok')} | "
                      f"{rev[REVERSAL_SPIKE]:.2f} | {load[LOAD_REVERSAL_SETTLED]:.2f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
