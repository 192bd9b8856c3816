"""Demo: a table-load reversal on the FMU shows what the anti-backlash drive is for.

With both motors unpowered (the self-locking worms hold), the table is
loaded with a torque that ramps to +T, back to zero, to -T and back to zero
(the classic torsional lost-motion test).  Lost motion is the difference of
the table angle at zero load after the + and after the - load.  The
conventional drive crosses its backlash gap at every reversal; the
preloaded double drive does not, until the load exceeds what the preload
holds.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from harness.cosim.master import Master
from harness.units import ARCSEC_PER_RAD


#: (label, FMU parameters, load amplitude T [N.m])
CASES = (
    ("conventional single worm, b = 10 um", {"drive.mode": 0, "mesh.backlash": 10e-6}, 200.0),
    ("double worm, defaults: b = 188 um, 5000 N", {"drive.mode": 1}, 200.0),
    ("double worm, load above the preload", {"drive.mode": 1}, 2000.0),
)
RAMP, HOLD, STEP = 0.1, 0.05, 1e-3  # s


def load_profile(t: float, amplitude: float) -> float:
    """0 -> +T -> 0 -> -T -> 0 with smooth (cosine) ramps of RAMP seconds and HOLD s plateaus."""
    seg = RAMP + HOLD
    levels = (0.0, amplitude, 0.0, -amplitude, 0.0)
    i = min(int(t // seg), 3)
    tau = t - i * seg
    start, end = levels[i], levels[i + 1]
    if tau >= RAMP:
        return end
    return start + (end - start) * (0.5 - 0.5 * math.cos(math.pi * tau / RAMP))


#: Table bearing without friction: the stiffness of the drive alone, without the bearing's hysteresis.
NO_BEARING_FRICTION = {"table.coulombTorque": 0.0, "table.staticTorque": 0.0, "table.viscousDamping": 0.0}


def _secant_stiffness(data, at_plus, at_minus, amplitude: float) -> float:
    """2 T / (angle at +T - angle at -T) [N.m/arcsec]."""
    swing = data["table.angle"][at_plus].mean() - data["table.angle"][at_minus].mean()
    return 2 * amplitude / (swing * ARCSEC_PER_RAD)


def run_demo(fmu_path: str | Path) -> list[dict]:
    """Run every case; return one dict of measured figures per case.

    ``stiffness_Nm_per_arcsec`` is the secant 2T / (theta(+T) - theta(-T)) with the
    table bearing's friction (its Coulomb torque shifts both plateaus, so it reads
    stiffer than the drive); ``stiffness_without_bearing_friction_Nm_per_arcsec`` is
    the same load case with that friction off: the drive's own stiffness.
    """
    seg = RAMP + HOLD
    stop = 4 * seg
    results = []
    with Master(fmu_path) as master:
        for label, params, amplitude in CASES:
            def load(t, y, a=amplitude):
                return {"table.loadTorque": load_profile(t, a)}

            data = master.run(stop, STEP, load, parameters=params)
            bare = master.run(stop, STEP, load, parameters={**params, **NO_BEARING_FRICTION})
            t = data["time"]
            after_plus = (t > 2 * seg - HOLD / 2) & (t <= 2 * seg)
            after_minus = t > 4 * seg - HOLD / 2
            at_plus = (t > seg - HOLD / 2) & (t <= seg)
            at_minus = (t > 3 * seg - HOLD / 2) & (t <= 3 * seg)
            lost = data["table.angle"][after_plus].mean() - data["table.angle"][after_minus].mean()
            results.append({
                "case": label,
                "load_amplitude_Nm": amplitude,
                "lost_motion_arcsec": lost * ARCSEC_PER_RAD,
                "stiffness_Nm_per_arcsec": _secant_stiffness(data, at_plus, at_minus, amplitude),
                "stiffness_without_bearing_friction_Nm_per_arcsec": _secant_stiffness(bare, at_plus, at_minus,
                                                                                      amplitude),
                "meshA_contact_at_plus_minus": (int(data["meshA.contact"][at_plus][-1]),
                                                int(data["meshA.contact"][at_minus][-1])),
                "meshB_contact_at_plus_minus": (int(data["meshB.contact"][at_plus][-1]),
                                                int(data["meshB.contact"][at_minus][-1])),
                "max_motor_drift_rad": float(np.max(np.abs(data["motorA.angle"]))),
            })
    return results


def format_results(results: list[dict]) -> str:
    """A short plain-text table of the demo results."""
    lines = [f"{'case':42s} {'load':>7s} {'lost motion':>12s} {'stiffness':>13s} {'w/o bearing':>12s}"
             "  contacts A/B at +T, -T",
             f"{'':42s} {'[N.m]':>7s} {'[arcsec]':>12s} {'[N.m/arcsec]':>13s} {'friction':>12s}"]
    for r in results:
        a, b = r["meshA_contact_at_plus_minus"], r["meshB_contact_at_plus_minus"]
        lines.append(f"{r['case']:42s} {r['load_amplitude_Nm']:7.0f} {r['lost_motion_arcsec']:12.3f} "
                     f"{r['stiffness_Nm_per_arcsec']:13.1f} {r['stiffness_without_bearing_friction_Nm_per_arcsec']:12.2f}"
                     f"  A {a[0]:+d}/{a[1]:+d}  B {b[0]:+d}/{b[1]:+d}")
    return "\n".join(lines)
