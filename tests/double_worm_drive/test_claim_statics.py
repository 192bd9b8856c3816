"""Item 2: statics against the closed-form static solution (friction off).

With friction off the worms cannot hold torque, so the motor torques fix the
worm forces: P_w = T / a (a = r_wh / i_w), the gear forces follow from the
wheel shaft balance P = P_w r_wh / r1, and the table load that balances them
is T_L = -r2 (P_A + P_B).  The axial equilibrium of the worms,
k_ax z_A = F_p - P_wA and k_ax z_B = -F_p - P_wB with F_p = F_0 - k_p (z_A - z_B),
gives the preload force.  Deflections are force / stiffness, beyond the
half-gap b of the flank in contact: a gear mesh carrying P > 0 sits at
u = r1 theta1 - r2 theta2 = b + P / k_m (P < 0: -b + P / k_m), so the
table trails the motor by a further b / r2 (the default gap is not zero).
"""
import math

import pytest

from tests.double_worm_drive.runs import FRICTIONLESS, SMOOTH_MESH, run
from double_worm_drive.model import DriveModel

# Damping changes the transient, not the static solution: make it settle quickly.
# Without friction the worm floats axially as a screw (inertia m_w + J_m / a^2 on k_ax, ~270 rad/s),
# damped only by the axial damper and the motor's viscous loss: make both large.
STIFF_DAMPING = {"mesh.dampingRatio": 0.7, "worm.meshDampingRatio": 0.7, "worm.axialDampingRatio": 2.0,
                 "motor.viscousDamping": 0.05}


def gap_side(force, b):
    """Mesh displacement [m] at the flank that carries ``force`` [N]: +b or -b."""
    return math.copysign(b, force)


def closed_form(model, TA, TB):
    a, rwh, r1, r2 = model.constants.r_wh / model.constants.i_w, model.constants.r_wh, model.constants.r1, model.constants.r2
    k_m, k_w, k_ax = model.constants.k_m, model.constants.k_w, model.constants.k_ax
    F0, k_p = model.params["preload.assemblyForce"], model.params["preload.stiffness"]
    b = model.constants.b
    PwA, PwB = TA / a, TB / a
    PA, PB = PwA * rwh / r1, PwB * rwh / r1
    d = (PwB - PwA + 2 * F0) / (k_ax + 2 * k_p)
    Fp = F0 - k_p * d
    zA = (Fp - PwA) / k_ax
    drive_te = -((r1 / (rwh * r2)) * (PwA / k_w - zA) + (gap_side(PA, b) + PA / k_m) / r2)
    return {"meshA.force": PA, "meshB.force": PB, "meshA.te": gap_side(PA, b) + PA / k_m,
            "meshB.te": gap_side(PB, b) + PB / k_m,
            "wormA.force": PwA, "wormB.force": PwB, "preload.force": Fp, "drive.te": drive_te}, -r2 * (PA + PB)


#: the default half-gap and none
GAPS = pytest.mark.parametrize("gap", [{}, {"mesh.backlash": 0.0}], ids=["default-gap", "no-gap"])


@GAPS
@pytest.mark.parametrize("TA, TB", [(3.0, -1.0), (0.5, -2.5)])
def test_double_drive_statics_match_closed_form(TA, TB, gap):
    model = DriveModel({**FRICTIONLESS, **SMOOTH_MESH, **STIFF_DAMPING, "drive.mode": 1, **gap})
    expected, TL = closed_form(model, TA, TB)
    _, rec = run(model, 1.0, 1e-3, lambda t: (TA, TB, TL), list(expected))
    for name, value in expected.items():
        assert rec[name][-1] == pytest.approx(value, rel=1e-6), name
    assert model.outputs()["meshA.contact"] == 1 and model.outputs()["meshB.contact"] == -1


@GAPS
def test_single_drive_statics_match_closed_form(gap):
    model = DriveModel({**FRICTIONLESS, **SMOOTH_MESH, **STIFF_DAMPING, "drive.mode": 0, **gap})
    TA = 2.0
    a, rwh, r1, r2 = model.constants.r_wh / model.constants.i_w, model.constants.r_wh, model.constants.r1, model.constants.r2
    PwA = TA / a
    PA = PwA * rwh / r1
    zA = -PwA / model.constants.k_ax
    uA = gap_side(PA, model.constants.b) + PA / model.constants.k_m
    expected = {"meshA.force": PA, "meshA.te": uA, "wormA.force": PwA,
                "drive.te": -((r1 / (rwh * r2)) * (PwA / model.constants.k_w - zA) + uA / r2)}
    _, rec = run(model, 1.0, 1e-3, lambda t: (TA, 0.0, -r2 * PA), list(expected))
    for name, value in expected.items():
        assert rec[name][-1] == pytest.approx(value, rel=1e-6), name
