"""Why the lost-motion test's final move is 8 mrad/s at 0.02 rad/s^2: the two alternatives of docs/results.md.

The conventional drive with b = 20 um, semi-closed, under the 1 kHz PID baseline and under the
industrial servo, lost motion at 0, 90 and 200 deg with 2 approaches per side (the ``lost-motion``
defaults), three times: with the test's final move (``harness.experiments.positioning.SLOW``), with a
final move at 2 mrad/s (the worm slides at 1.4 x its Stribeck velocity, on the falling part of the
friction curve), and with a deceleration of 0.1 rad/s^2 (I_t a = 4.6 N.m, close to the table
bearing's 5 N.m Coulomb torque).  Prints the lost motion and the signed offsets [arcsec].

Usage: python examples/final_move_choices.py [--fmu dist/native/DoubleWormDrive.fmu]
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

from harness.cosim.master import DEFAULT_FMU, Master
from harness.experiments import positioning
from harness.servo.drives import make_config

#: label -> final move (speed [rad/s], acceleration [rad/s^2])
FINAL_MOVES = {"the test's final move": positioning.SLOW,
               "2 mrad/s (Stribeck region)": (2e-3, positioning.SLOW[1]),
               "0.1 rad/s^2 deceleration": (positioning.SLOW[0], 0.1)}
POSITIONS = [math.radians(p) for p in (0.0, 90.0, 200.0)]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", type=Path, default=DEFAULT_FMU)
    args = parser.parse_args(argv)
    default = positioning.SLOW
    print("| final move | servo | lost motion | offsets + side | offsets - side |\n|---|---|---|---|---|")
    with Master(args.fmu) as master:
        for label, slow in FINAL_MOVES.items():
            for controller in ("pid", "industrial"):
                positioning.SLOW = slow  # read by each positioning move of lost_motion
                try:
                    result, _ = positioning.lost_motion(master, make_config("single-b20", "semi", controller=controller),
                                                        POSITIONS, repeats=2)
                finally:
                    positioning.SLOW = default
                plus = [round(float(x), 1) for row in result["offsets_plus_side_arcsec"] for x in row]
                minus = [round(float(x), 1) for row in result["offsets_minus_side_arcsec"] for x in row]
                print(f"| {label} | {controller} | {result['lost_motion_arcsec']:.2f} | {plus} | {minus} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
