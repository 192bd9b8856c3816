"""The paper's single-mesh configuration of the model, its dimensionless parameters and start state.

The paper: "Nonlinear Dynamic Characteristics of a Double Worm Gear Anti-Backlash Drive Mechanism".

Paper section 2.3 and Table 1: zeta = c / (2 m_e omega_0), k_a = k_n / k_m,
Omega = omega_e / omega_0, f0 = F_m / (m_e l omega_0^2), f_a = eps_1 / l, with
omega_0 = sqrt(k_m / m_e), m_e = I1 I2 / (I1 r2^2 + I2 r1^2) and F_m = T1 / r1.
In :data:`PAPER_CONFIG` the model's gear mesh obeys the paper's eq. (8), so
x = (delta - eps) / l obeys eq. (10) with one STE harmonic (docs/model.md).
"""
from __future__ import annotations

import math

#: One mesh, rigid lossless worm stage, small gear alone on its shaft, no table friction,
#: b = 0 and the paper's damping-in-gap K(t) form.
PAPER_CONFIG = {
    "preset": "paper", "drive.mode": 0, "worm.rigid": True, "preload.assemblyForce": 0.0,
    "worm.wheelInertia": 0.0, "motor.inertia": 1e-12, "mesh.backlash": 0.0,
    "mesh.dampingInGap": True, "mesh.energyConsistent": False,
    "table.coulombTorque": 0.0, "table.staticTorque": 0.0, "table.viscousDamping": 0.0,
}
L_CHAR = 1e-6  #: characteristic length l [m] (paper section 3)
T1 = 400.0  #: input torque on the active gear [N.m] (Table 2)
INPUT_SPEED = 2 * math.pi * 24 / 60  #: 24 r/min [rad/s] (Table 2)


def dimensionless(model, torque: float = T1, speed: float = INPUT_SPEED, length: float = L_CHAR) -> dict:
    """The paper's derived and dimensionless parameters, from a model's own parameters.

    torque: input torque T1 on the small gear [N.m]; speed: small-gear speed
    [rad/s]; length: characteristic length l [m].  Adds ``b`` = mesh half-gap / l.
    """
    k = model.constants
    I1, I2 = model.params["gear.pinionInertia"], model.params["table.inertia"]
    r1, r2 = k.r1, k.r2
    m_e = I1 * I2 / (I1 * r2 ** 2 + I2 * r1 ** 2)
    k_m = k.k_m
    w0 = math.sqrt(k_m / m_e)
    c = 2 * model.params["mesh.dampingRatio"] * math.sqrt(k_m * m_e)
    w_e = model.params["gear.pinionTeeth"] * speed
    F_m = torque / r1
    return {"m_e": m_e, "F_m": F_m, "omega_0": w0, "omega_e": w_e, "zeta": c / (2 * m_e * w0),
            "k_a": k.k_n / k_m, "Omega": w_e / w0, "f0": F_m / (m_e * length * w0 ** 2),
            "f_a": model.preset_values["ste_amplitudes"][0] / length,
            "b": model.params["mesh.backlash"] / length}


def start(model, x0: float = 0.5, v0: float = 0.5, torque: float = T1, speed: float = INPUT_SPEED,
          length: float = L_CHAR) -> dict:
    """Set the paper's initial condition x(0) = x0, x'(0) = v0 and its mean load; return ``dimensionless``.

    The small gear turns at the input speed as a rigid body with the table;
    u = delta - eps(psi) with psi(0) = 0 carries the initial deflection.
    """
    d = dimensionless(model, torque, speed, length)
    w0, we = d["omega_0"], d["omega_e"]
    eps1 = model.preset_values["ste_amplitudes"][0]
    delta, delta_dot = length * x0, length * w0 * v0 + eps1 * we
    k = model.constants
    w1 = k.w1
    model.state = [(-w1 * delta / k.r1) / k.rho, (speed - w1 * delta_dot / k.r1) / k.rho,
                   (1 - w1) * delta / k.r1, speed + (1 - w1) * delta_dot / k.r1]
    model.set_inputs(torque / k.i_w, 0.0, -d["F_m"] * k.r2)
    return d


def x_dimensionless(model, state=None, length: float = L_CHAR) -> float:
    """x = (delta - eps(psi)) / l of mesh A at ``state`` (default: the model's state)."""
    out: dict = {}
    model.derivatives(state, out=out)
    eps, _ = model.ste(out["meshA.phase"])
    return (out["meshA.te"] - eps) / length
