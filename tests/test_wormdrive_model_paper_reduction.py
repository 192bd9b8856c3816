"""Item 5: in the paper's configuration the model reduces to eq. (10).

Configuration: drive.mode 0 (one mesh), rigid lossless worm stage, worm-wheel
and motor inertia ~0 (so I1 is the small gear alone), no table friction,
b = 0, the paper's damping-in-gap K(t) form, one STE harmonic, input torque
400 N.m on the small gear and the balancing mean load F_m r2 on the table,
small gear at 24 r/min.  Eq. (10) with one harmonic is
x'' + 2 zeta x' + (1 + k_a cos Omega tau) x = f0 + f_a Omega^2 sin(Omega tau),
solved here with scipy (DOP853, rtol 1e-10) using zeta, k_a, Omega, f0, f_a
computed from the model's own parameters by the definitions of Table 1.
"""
import math

import numpy as np
from scipy.integrate import solve_ivp

from wormdrive_model import DriveModel

PAPER_CONFIG = {
    "preset": "paper", "drive.mode": 0, "worm.rigid": True, "preload.assemblyForce": 0.0,
    "worm.wheelInertia": 0.0, "motor.inertia": 1e-12, "mesh.backlash": 0.0,
    "mesh.dampingInGap": True, "mesh.energyConsistent": False,
    "table.coulombTorque": 0.0, "table.staticTorque": 0.0, "table.viscousDamping": 0.0,
}
L_CHAR = 1e-6  # characteristic length l [m] (paper section 3)
T1 = 400.0  # input torque on the active gear [N.m] (Table 2)
INPUT_SPEED = 2 * math.pi * 24 / 60  # 24 r/min (Table 2)


def dimensionless(model):
    I1, I2 = model.params["gear.pinionInertia"], model.params["table.inertia"]
    r1, r2 = model.r1, model.r2
    m_e = I1 * I2 / (I1 * r2 ** 2 + I2 * r1 ** 2)
    k_m = model.k_m
    w0 = math.sqrt(k_m / m_e)
    c = 2 * model.params["mesh.dampingRatio"] * math.sqrt(k_m * m_e)
    w_e = model.params["gear.pinionTeeth"] * INPUT_SPEED
    F_m = T1 / r1
    return {"m_e": m_e, "F_m": F_m, "omega_0": w0, "omega_e": w_e, "zeta": c / (2 * m_e * w0),
            "k_a": model.k_n / k_m, "Omega": w_e / w0, "f0": F_m / (m_e * L_CHAR * w0 ** 2),
            "f_a": model.preset_values["ste_amplitudes"][0] / L_CHAR}


def test_dimensionless_parameters_round_to_the_paper():
    d = dimensionless(DriveModel(PAPER_CONFIG))
    assert round(d["m_e"], 3) == 5.150 and round(d["F_m"]) == 5128
    assert round(d["omega_0"], 3) == 1393.466 and round(d["omega_e"], 3) == 60.319
    assert round(d["zeta"], 2) == 0.05 and round(d["k_a"], 1) == 0.1 and round(d["Omega"], 3) == 0.043
    assert round(d["f0"], 1) == 512.8 and round(d["f_a"], 1) == 1538.4


def test_model_reproduces_eq_10():
    model = DriveModel(PAPER_CONFIG)
    d = dimensionless(model)
    w0, we = d["omega_0"], d["omega_e"]
    x0, v0 = 0.5, 0.5  # paper section 3
    eps1 = model.preset_values["ste_amplitudes"][0]
    # u = delta - eps(psi) with psi(0) = 0: delta(0) = l x0, d delta/dt = l w0 v0 + eps1 w_e
    delta, delta_dot = L_CHAR * x0, L_CHAR * w0 * v0 + eps1 * we
    # split into the rigid-body angle (turning at the input speed) and the mesh deflection
    w1 = model.w1
    th1, th1d = (1 - w1) * delta / model.r1, INPUT_SPEED + (1 - w1) * delta_dot / model.r1
    th2, th2d = (-w1 * delta / model.r1) / model.rho, (INPUT_SPEED - w1 * delta_dot / model.r1) / model.rho
    model.x = [th2, th2d, th1, th1d]
    model.set_inputs(T1 / model.i_w, 0.0, -d["F_m"] * model.r2)

    step = 1e-3
    n = int(math.ceil(500 / w0 / step))
    x_model = [x0]
    for _ in range(n):
        model.advance(step)
        out = model.outputs()
        eps, _ = model.ste(out["meshA.phase"])
        x_model.append((out["meshA.te"] - eps) / L_CHAR)
    tau = np.arange(n + 1) * step * w0

    z, ka, Om, f0, fa = d["zeta"], d["k_a"], d["Omega"], d["f0"], d["f_a"]

    def eq10(t, y):
        return [y[1], -2 * z * y[1] - (1 + ka * math.cos(Om * t)) * y[0] + f0 + fa * Om ** 2 * math.sin(Om * t)]

    ref = solve_ivp(eq10, (0, tau[-1]), [x0, v0], t_eval=tau, method="DOP853", rtol=1e-10, atol=1e-10)
    assert tau[-1] >= 500
    err = np.max(np.abs(np.array(x_model) - ref.y[0])) / np.max(np.abs(ref.y[0]))
    assert err < 1e-4
