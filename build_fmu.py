"""Build ``dist/DoubleWormDrive.fmu``, ``dist/PositionController.fmu`` and ``dist/RotaryTableLoop.ssp``.

The top-level entry of a checkout; the same as ``python -m harness build``
(:func:`harness.cosim.build.build_all`).  Usage: ``python build_fmu.py [--out DIR]``.
"""
from harness.cli import main

if __name__ == "__main__":
    import sys

    raise SystemExit(main(["build", *sys.argv[1:]]))
