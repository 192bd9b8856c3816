"""Item 6: preloaded double drive holds opposite-flank contact; a table load separates a mesh.

Reference: a linear static analysis written here from docs/model.md, not
from the model code.  Coordinates q = [th2, phiA, zA, th1, phiB, zB, th3].
Elements: gear meshes (k_m, contact A on +1 offset by b, B on -1), worm
meshes k_w, axial supports k_ax, preload spring (F_0, k_p) pushing z_A
positive and z_B negative, and the worm friction stick springs k_s.  The
assembly state is solved with both worm shafts held (phi = 0) and the
friction forces as unknowns; the stick springs then keep their slip
positions while the table load T_L is applied.  With every element linear
in that contact state, mesh B's force is affine in T_L and the separation
load is where it reaches zero.  Table friction is off so the reference is
linear; worm friction is on with the default (self-locking) parameters.
"""
import math

import numpy as np
import pytest

from tests.double_worm_drive.runs import SMOOTH_MESH
from double_worm_drive.model import DriveModel

PARAMS = {**SMOOTH_MESH, "drive.mode": 1, "mesh.backlash": 5e-6,
          "table.coulombTorque": 0.0, "table.staticTorque": 0.0, "table.viscousDamping": 0.0}


def reference_separation_loads(model):
    p = model.params
    r1, r2, k_m, b = model.constants.r1, model.constants.r2, model.constants.k_m, p["mesh.backlash"]
    rwh, i_w, lam = p["worm.wheelRadius"], p["worm.ratio"], p["worm.leadAngle"]
    a = rwh / i_w
    r_w = a / math.tan(lam)
    k_w, k_ax, k_s = p["worm.meshStiffness"], p["worm.axialStiffness"], p["worm.frictionStiffness"]
    F0, k_p = p["preload.assemblyForce"], p["preload.stiffness"]
    n = 7
    TH2, PHI, Z, THP = 0, (1, 4), (2, 5), (3, 6)
    K = np.zeros((n, n))
    f = np.zeros(n)

    def vec(entries):
        g = np.zeros(n)
        for i, v in entries:
            g[i] = v
        return g

    g_mesh = [vec([(THP[c], r1), (TH2, -r2)]) for c in range(2)]
    for c, side in ((0, 1.0), (1, -1.0)):
        K += k_m * np.outer(g_mesh[c], g_mesh[c])
        f += k_m * side * b * g_mesh[c]  # force k_m (delta - side b) acts along -g
        gw = vec([(PHI[c], a), (Z[c], 1.0), (THP[c], -rwh)])
        K += k_w * np.outer(gw, gw)
        K += k_ax * np.outer(vec([(Z[c], 1.0)]), vec([(Z[c], 1.0)]))
    gp = vec([(Z[0], 1.0), (Z[1], -1.0)])
    K += k_p * np.outer(gp, gp)
    f += F0 * gp
    g_slip = [vec([(PHI[c], r_w * math.cos(lam)), (Z[c], -math.sin(lam)), (THP[c], math.sin(lam) * rwh)])
              for c in range(2)]
    # assembly: K q + sum F_c g_c = f with phi_A = phi_B = 0; unknowns q (free coords) and F_A, F_B
    free = [0, 2, 3, 5, 6]
    A = np.zeros((n, 7))
    A[:, :5] = K[:, free]
    A[:, 5], A[:, 6] = g_slip[0], g_slip[1]
    sol = np.linalg.solve(A, f)
    q_asm = np.zeros(n)
    q_asm[free] = sol[:5]
    slip = [g_slip[c] @ q_asm - sol[5 + c] / k_s for c in range(2)]
    # loaded: stick springs k_s (g.q - slip) join the stiffness
    K_load = K + sum(k_s * np.outer(g, g) for g in g_slip)
    f_load = f + sum(k_s * s * g for s, g in zip(slip, g_slip))
    q0 = np.linalg.solve(K_load, f_load)
    q1 = np.linalg.solve(K_load, vec([(TH2, 1.0)]))
    force = lambda q, c, side: k_m * (g_mesh[c] @ q - side * b)  # noqa: E731
    PA0, PB0 = force(q0, 0, 1.0), force(q0, 1, -1.0)
    dPA, dPB = k_m * g_mesh[0] @ q1, k_m * g_mesh[1] @ q1
    return {"PA0": PA0, "PB0": PB0, "T_sep_B": -PB0 / dPB, "T_sep_A": -PA0 / dPA}


def test_at_rest_meshes_hold_opposite_flanks_with_the_reference_forces():
    model = DriveModel(PARAMS)
    ref = reference_separation_loads(model)
    out = model.outputs()
    assert (out["meshA.contact"], out["meshB.contact"]) == (1, -1)
    assert out["meshA.force"] == pytest.approx(ref["PA0"], rel=1e-9)
    assert out["meshB.force"] == pytest.approx(ref["PB0"], rel=1e-9)
    for _ in range(50):  # at rest it stays at rest: the friction holds the preload
        model.advance(1e-3)
    assert model.outputs()["meshA.force"] == pytest.approx(ref["PA0"], rel=1e-9)


@pytest.mark.parametrize("mesh, sign", [("B", -1.0), ("A", 1.0)])
def test_ramped_table_load_separates_one_mesh_at_the_analytic_load(mesh, sign):
    model = DriveModel(PARAMS)
    ref = reference_separation_loads(model)
    t_sep = ref[f"T_sep_{mesh}"]
    assert math.copysign(1.0, t_sep) == sign
    ramp_time, step = 0.6, 1e-3  # separation at ~0.4 s: quasi-static against the 85 Hz lowest mode
    rate = 1.5 * t_sep / ramp_time
    other = "A" if mesh == "B" else "B"
    for k in range(int(ramp_time / step)):
        load = rate * k * step
        model.set_inputs(0.0, 0.0, load)
        model.advance(step)
        out = model.outputs()
        if out[f"mesh{mesh}.contact"] == 0:
            break
    else:
        pytest.fail(f"mesh {mesh} never separated")
    assert load == pytest.approx(t_sep, rel=0.02)
    assert out[f"mesh{other}.contact"] == (1 if other == "A" else -1)
