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
import pytest
from scipy.integrate import solve_ivp

from double_worm_drive.paper_configuration import PAPER_CONFIG, dimensionless, start, x_dimensionless
from double_worm_drive.model import DriveModel


def test_dimensionless_parameters_round_to_the_paper():
    d = dimensionless(DriveModel(PAPER_CONFIG))
    assert round(d["m_e"], 3) == 5.150 and round(d["F_m"]) == 5128
    assert round(d["omega_0"], 3) == 1393.466 and round(d["omega_e"], 3) == 60.319
    assert round(d["zeta"], 2) == 0.05 and round(d["k_a"], 1) == 0.1 and round(d["Omega"], 3) == 0.043
    assert round(d["f0"], 1) == 512.8 and round(d["f_a"], 1) == 1538.4


def test_model_reproduces_eq_10():
    model = DriveModel(PAPER_CONFIG)
    x0, v0 = 0.5, 0.5  # paper section 3
    d = start(model, x0, v0)
    w0 = d["omega_0"]
    step = 1e-3
    n = int(math.ceil(500 / w0 / step))
    x_model = [x_dimensionless(model)]
    for _ in range(n):
        model.advance(step)
        x_model.append(x_dimensionless(model))
    tau = np.arange(n + 1) * step * w0

    z, ka, Om, f0, fa = d["zeta"], d["k_a"], d["Omega"], d["f0"], d["f_a"]

    def eq10(t, y):
        return [y[1], -2 * z * y[1] - (1 + ka * math.cos(Om * t)) * y[0] + f0 + fa * Om ** 2 * math.sin(Om * t)]

    ref = solve_ivp(eq10, (0, tau[-1]), [x0, v0], t_eval=tau, method="DOP853", rtol=1e-10, atol=1e-10)
    assert x_model[0] == pytest.approx(x0, rel=1e-9)
    assert tau[-1] >= 500
    err = np.max(np.abs(np.array(x_model) - ref.y[0])) / np.max(np.abs(ref.y[0]))
    assert err < 1e-4
