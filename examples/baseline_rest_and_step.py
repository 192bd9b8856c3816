"""The 1 kHz baselines at rest and on a small step: the two tables of docs/results.md that come from them.

1. "Fully closed loop at rest": move to 1 mrad, wait 1 s, then look for a limit cycle of the table
   angle over 1 s (``harness.experiments.tracking.hold_at_rest``), for the conventional drive
   (b = 20 um) and the double drive under the P-PI cascade and a single PID on the table encoder,
   with and without the table's friction.
2. "Linear design against co-simulation": the python-control prediction of a 1e-4 rad step
   against the co-simulated one (overshoot, rise time, 2 % settling), the semi-closed PID on the
   gapless conventional drive and the fully closed cascade on the double drive.

Usage: python examples/baseline_rest_and_step.py [--fmu dist/native/DoubleWormDrive.fmu]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import control as ct
import numpy as np

from harness.cosim.master import DEFAULT_FMU, Master
from harness.experiments.tracking import hold_at_rest
from harness.metrics.tracking import step_metrics
from harness.servo.design import cascade_closed_loop, design, design_cascade
from harness.servo.drives import make_config
from harness.servo.loop import run_loop

NO_TABLE_FRICTION = {"table.coulombTorque": 0.0, "table.staticTorque": 0.0}
NO_STRIBECK = {"worm.staticFrictionCoefficient": 0.06}
FRICTIONLESS = {**NO_TABLE_FRICTION, "worm.frictionCoefficient": 0.0, "worm.staticFrictionCoefficient": 0.0}
REST = [  # (row label, drive, controller, overrides)
    ("conventional b = 20 um, cascade, table frictionless", "single-b20", "cascade", NO_TABLE_FRICTION),
    ("conventional b = 20 um, cascade, default friction", "single-b20", "cascade", {}),
    ("conventional b = 20 um, single PID, table frictionless", "single-b20", "pid", NO_TABLE_FRICTION),
    ("conventional b = 20 um, single PID, default friction", "single-b20", "pid", {}),
    ("double, cascade, mu_s = mu, table frictionless", "double", "cascade", {**NO_STRIBECK, **NO_TABLE_FRICTION}),
    ("double, cascade, mu_s = mu, default table friction", "double", "cascade", NO_STRIBECK),
    ("double, cascade, default mu_s, default friction", "double", "cascade", {}),
    ("double, cascade, default mu_s, table frictionless", "double", "cascade", NO_TABLE_FRICTION),
]
STEP = 1e-4  # rad: small enough that the torque stays far from its limit


def _step(master, config, t, measured) -> dict:
    rec = run_loop(master, config, lambda time: (STEP, 0.0), float(t[-1]) + 1e-3)
    return step_metrics(rec["time"], rec[measured] / STEP, 1.0)


def _row(label: str, m: dict) -> str:
    return (f"| {label} | {m['overshoot_percent']:.1f} % | {1e3 * m['rise_time_s']:.0f} ms | "
            f"{1e3 * m['settling_time_s']:.0f} ms |")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", type=Path, default=DEFAULT_FMU)
    args = parser.parse_args(argv)
    with Master(args.fmu) as master:
        print("| drive, loop, controller, friction | amplitude | period | mean error | limit cycle |")
        print("|---|---|---|---|---|")
        for label, drive, controller, overrides in REST:
            r, _ = hold_at_rest(master, make_config(drive, "full", overrides, controller=controller))
            period = f"{1e3 * r['period_s']:.0f} ms" if r["limit_cycle"] and r["period_s"] else "-"
            print(f"| {label} | {r['amplitude_arcsec']:.3g} arcsec | {period} | {r['mean_error_arcsec']:.3g} arcsec | "
                  f"{'yes' if r['limit_cycle'] else 'no'} |", flush=True)

        print("\n| step, 1e-4 rad | overshoot | rise time | 2 % settling |\n|---|---|---|---|")
        t = np.arange(0, 0.5, 1e-3)
        config = make_config("single-b0", "semi", overrides=FRICTIONLESS, controller="pid")
        model = design(config.plant, "semi")["model"]
        loop = ct.c2d(config.gains.transfer_function(), 1e-3, "tustin") * ct.c2d(model.plant("semi"), 1e-3, "zoh")
        print(_row("conventional b = 0, semi, PID: linear prediction",
                   step_metrics(t, ct.step_response(ct.feedback(loop, 1), T=t).outputs, 1.0)))
        print(_row("conventional b = 0, semi, PID: co-simulation, friction off", _step(master, config, t, "measured")))
        config = make_config("single-b0", "semi", controller="pid")
        print(_row("conventional b = 0, semi, PID: co-simulation, default friction",
                   _step(master, config, t, "measured")), flush=True)
        t = np.arange(0, 0.3, 1e-3)
        config = make_config("double", "full", overrides=FRICTIONLESS, controller="cascade")
        d = design_cascade(config.plant, "full")
        closed = cascade_closed_loop(d["model"], config.cascade, 1e-3, "full")
        print(_row("double, full, cascade: linear prediction",
                   step_metrics(t, ct.step_response(closed, T=t).outputs[1, 0], 1.0)))
        print(_row("double, full, cascade: co-simulation, frictionless", _step(master, config, t, "table.angle")))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
