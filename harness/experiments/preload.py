"""Preload sufficiency: lost motion of the double drive under a steady plus alternating table load."""
from __future__ import annotations

import math

import numpy as np
from double_worm_drive.constants import drive_constants
from double_worm_drive.model import DriveModel
from double_worm_drive.parameters import validate
from double_worm_drive.preload import minimum_preload, separation_load

from harness.units import ARCSEC_PER_RAD


def preload_sweep(master, preloads, steady_load: float, disturbance: float, frequency: float = 10.0,
                  cycles: int = 4, ramp: float = 0.1, backlash: float = 10e-6, threshold: float = 0.5,
                  step: float = 1e-3, progress=None) -> dict:
    """Lost motion of the double drive under a steady plus alternating table load, against the preload.

    Both motors are unpowered: the self-locking worms hold, so no controller
    takes part.  The table load ramps (cosine, ``ramp`` s) to ``steady_load``
    [N.m] and then alternates by +-``disturbance`` at ``frequency`` [Hz], like a
    milling cutter's tooth-pass torque.  Lost motion is the table's
    peak-to-peak angle over the last two cycles minus the elastic part
    2 disturbance / K (K: the drive's table stiffness with every contact
    closed, the worms stuck and the table bearing sliding, from the model's
    linearisation), in arcsec.  A preload is sufficient when neither mesh
    leaves its flank and the lost motion is below ``threshold``.  (A very small
    preload can also show little lost motion: the loaded deflection then
    exceeds the gap and mesh B closes on its *other* flank; that case counts as
    separated.)

    The analytic estimate is :func:`analytic_min_preload`.
    """
    t1 = ramp + 0.05
    stop = round(t1 + cycles / frequency, 9)
    w = 2 * math.pi * frequency

    def load(t):
        base = steady_load * (0.5 - 0.5 * math.cos(math.pi * min(t / ramp, 1.0)))
        return base + (disturbance * math.sin(w * (t - t1)) if t > t1 else 0.0)

    rows = []
    for n, f0 in enumerate(preloads):
        params = {"drive.mode": 1, "mesh.backlash": backlash, "preload.assemblyForce": float(f0),
                  "solver.internalStep": 4e-5}
        model = DriveModel(params)
        p0 = model.outputs()["meshA.force"]
        # elastic reference: worms stuck (they self-lock), table bearing sliding (the load is far above it)
        sliding_table = DriveModel({**params, "table.coulombTorque": 0.0, "table.staticTorque": 0.0}, assemble=False)
        stiffness = sliding_table.table_stiffness()
        data = master.run(stop, step, lambda t, y: {"table.loadTorque": load(t)}, parameters=params)
        sel = data["time"] >= stop - 2.0 / frequency
        ptp = float(np.ptp(data["table.angle"][sel])) * ARCSEC_PER_RAD
        elastic = 2.0 * disturbance / stiffness * ARCSEC_PER_RAD
        separated = bool(np.any(data["meshA.contact"][sel] != 1) or np.any(data["meshB.contact"][sel] != -1))
        rows.append({"preload_N": float(f0), "mesh_preload_N": float(p0),
                     "separation_load_Nm": separation_load(model.constants, p0),
                     "ptp_arcsec": ptp, "elastic_ptp_arcsec": elastic, "lost_motion_arcsec": ptp - elastic,
                     "mesh_separated": separated})
        if progress:
            progress(n + 1, len(preloads))
    ok = [r["preload_N"] for r in rows if r["lost_motion_arcsec"] < threshold and not r["mesh_separated"]]
    analytic = analytic_min_preload({"drive.mode": 1, "mesh.backlash": backlash}, abs(steady_load) + disturbance)
    return {"steady_load_Nm": steady_load, "disturbance_Nm": disturbance, "frequency_Hz": frequency,
            "backlash_m": backlash, "threshold_arcsec": threshold, "rows": rows,
            "smallest_sufficient_preload_N": min(ok) if ok else None, **analytic}


def analytic_min_preload(params: dict, max_load: float) -> dict:
    """Closed-form smallest assembly force [N] for a table load ``max_load`` [N.m] (``double_worm_drive.preload``)."""
    p = validate(params)
    return minimum_preload(drive_constants(p), p["preload.stiffness"], max_load)
