"""Item 8: the conventional drive (mode 0) with half-gap b has a table dead band 2b / r_b2.

Motor A turns forward, then in reverse, at a steady speed set by its own
viscous loss (0.1 N.m.s/rad, about 0.2 rad/s), with the worm frictionless.
The table has a Coulomb friction of 0.5 N.m, which holds it while the motor
crosses the gap and keeps it on the driving flank while it moves (the mesh
and worm meshes are well damped so the first impact does not ring).  drive.te (table angle
minus the angle motor A implies) is -b/r_b2 while the drive flank pushes and
+b/r_b2 after the reversal, so the lost motion between the two directions is
2b / r_b2.  With a stiff axial support (1e9 N/m) the chain compliance at the
table is ~6e-8 rad per N.m, mostly the worm mesh, so the elastic wind-up of
the friction torque adds ~6e-8 rad: 0.3 % of 2b / r_b2 at b = 5 um.
"""
import numpy as np
import pytest

from tests.double_worm_drive.runs import SMOOTH_MESH, run
from double_worm_drive.model import DriveModel


@pytest.mark.parametrize("b", [5e-6, 20e-6])
def test_reversal_dead_band_is_twice_the_half_gap_over_base_radius(b):
    params = {**SMOOTH_MESH, "drive.mode": 0, "mesh.backlash": b,
              "worm.frictionCoefficient": 0.0, "worm.staticFrictionCoefficient": 0.0,
              "table.coulombTorque": 0.5, "table.staticTorque": 0.5, "table.viscousDamping": 0.0,
              "motor.viscousDamping": 0.1, "worm.axialStiffness": 1e9, "mesh.dampingRatio": 0.5,
              "worm.meshDampingRatio": 0.5}
    model = DriveModel(params)
    r_b2 = model.params["custom.wheelRadius"]  # the base radius of the 192-tooth gear
    torque = 0.02  # N.m at the motor
    t, rec = run(model, 1.0, 1e-3, lambda t: (torque if t < 0.5 else -torque, 0.0, 0.0),
                 ["drive.te", "table.speed", "meshA.contact"])
    fwd = (t > 0.3) & (t < 0.5)
    rev = (t > 0.8)
    assert np.all(rec["table.speed"][fwd] > 0) and np.all(rec["table.speed"][rev] < 0)
    assert np.all(rec["meshA.contact"][fwd] == 1) and np.all(rec["meshA.contact"][rev] == -1)
    dead_band = rec["drive.te"][rev].mean() - rec["drive.te"][fwd].mean()
    assert dead_band == pytest.approx(2 * b / r_b2, rel=0.01)
