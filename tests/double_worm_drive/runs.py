"""Helpers that drive the pure model like a co-simulation master (integer time t = k H)."""
from __future__ import annotations

import numpy as np

from double_worm_drive.model import DriveModel

#: Parameters that switch every friction element off.
FRICTIONLESS = {
    "worm.frictionCoefficient": 0.0, "worm.staticFrictionCoefficient": 0.0,
    "table.coulombTorque": 0.0, "table.staticTorque": 0.0, "table.viscousDamping": 0.0,
}
#: Parameters that switch every damper off (friction separately).
UNDAMPED = {
    "mesh.dampingRatio": 0.0, "worm.meshDampingRatio": 0.0, "worm.axialDampingRatio": 0.0,
    "worm.frictionDampingRatio": 0.0, "table.frictionDampingRatio": 0.0, "motor.viscousDamping": 0.0,
}
#: A custom preset with constant mesh stiffness and no STE.
SMOOTH_MESH = {
    "preset": "custom", "custom.stiffnessRatio": 0.0,
    "custom.ste1.amplitude": 0.0, "custom.ste2.amplitude": 0.0, "custom.ste3.amplitude": 0.0,
}


def run(model: DriveModel, t_end: float, step: float, inputs, names):
    """Step ``model`` to ``t_end``; ``inputs(t) -> (TA, TB, TL)`` held over each step.

    Returns ``(t, {name: array})`` sampled at t = k step, k = 0..N.
    """
    n = int(round(t_end / step))
    rec = {name: np.empty(n + 1) for name in names}
    t = np.arange(n + 1) * step
    out = model.outputs()
    for name in names:
        rec[name][0] = out[name]
    for k in range(n):
        model.set_inputs(*inputs(t[k]))
        model.advance(step)
        out = model.outputs()
        for name in names:
            rec[name][k + 1] = out[name]
    return t, rec


def chain_compliance(params) -> float:
    """Table-side compliance [rad/(N.m)] of one chain with its motor held and its worm sliding.

    Three springs in series: the gear mesh k_m r_b2^2, the worm mesh and the
    worm's axial support, each referred to the table by (r_wh r_b2 / r_b1)^2.
    """
    model = DriveModel(params, assemble=False)
    p = model.params
    r1, r2, rwh = model.constants.r1, model.constants.r2, p["worm.wheelRadius"]
    return (1 / (model.constants.k_m * r2 ** 2)
            + (r1 / (r2 * rwh)) ** 2 * (1 / p["worm.meshStiffness"] + 1 / p["worm.axialStiffness"]))
