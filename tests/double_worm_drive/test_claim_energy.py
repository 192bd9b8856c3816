"""Item 4: undamped, frictionless, unexcited drive conserves energy.

The drive starts from its preloaded assembly state with the worm shafts
released and the whole drive spinning as a rigid body (table at 2 rad/s, so
the meshes run through about 60 mesh cycles a second): with friction off
nothing holds the worms, so they unscrew against their axial supports and
the energy circulates between the preload spring, the meshes and the
inertias.  Total energy (kinetic + elastic, preload
spring included) must stay constant.  With ``mesh.energyConsistent`` the
position-dependent mesh stiffness and STE derive from a potential, so the
iso6336 preset (k_n > 0, three STE harmonics) conserves energy too; the
paper's K(t) form does not, which the last test shows.
"""
import numpy as np
import pytest

from tests.double_worm_drive.runs import FRICTIONLESS, SMOOTH_MESH, UNDAMPED
from double_worm_drive.layout import TABLE, rate
from double_worm_drive.model import DriveModel


TABLE_SPEED = 2.0  # rad/s


def spin(model, table_speed):
    """Add a rigid-body rotation: every angle turns at its kinematic ratio to the table."""
    x = model.state
    x[rate(TABLE)] += table_speed
    for chain in model.layout.chains:
        x[rate(chain.pinion)] += table_speed * model.constants.rho
        x[rate(chain.phi)] += table_speed * model.constants.rho * model.constants.i_w
    model.state = x


#: No gear-mesh gap: with friction off the unscrewing worms would let the meshes open and rattle
#: across the default gap, and each impact's force kink costs RK4 its order (that is not the claim).
NO_GAP = {"mesh.backlash": 0.0}


def energy_history(params, t_end=1.0, step=1e-3):
    model = DriveModel({**FRICTIONLESS, **UNDAMPED, **NO_GAP, **params})
    spin(model, TABLE_SPEED)
    e0 = model.energy()
    energies, kinetic = [], []
    for _ in range(int(round(t_end / step))):
        model.advance(step)
        energies.append(model.energy())
        kinetic.append(0.5 * sum(m * v * v for m, v in zip(model.constants.masses, model.state[1::2])))
    return e0, np.array(energies), np.array(kinetic), model


@pytest.mark.parametrize("params", [SMOOTH_MESH, {"preset": "iso6336"}, {"preset": "paper"}],
                         ids=["constant-K", "iso6336-Kn-STE", "paper"])
def test_energy_is_conserved_over_one_second(params):
    e0, energies, kinetic, model = energy_history({**params, "drive.mode": 1})
    exchanged = np.ptp(kinetic)
    assert exchanged > 1e-4 * abs(e0), "the test must actually exchange energy"
    drift = np.max(np.abs(energies - e0))
    assert drift / abs(e0) < 1e-6  # relative to the total energy (the criterion)
    assert drift / exchanged < 1e-5  # and, sharper, to the energy that moved between stores


def test_paper_time_varying_form_is_not_conservative():
    """K(psi) without its potential force pumps energy: the energy-consistent terms matter."""
    e0, energies, _, _ = energy_history({"preset": "paper", "drive.mode": 1, "mesh.energyConsistent": False},
                                        t_end=0.3)
    assert np.max(np.abs(energies - e0)) / abs(e0) > 1e-2


@pytest.mark.parametrize("params", [{}, {"drive.mode": 0}, {"preset": "paper"}], ids=["double", "single", "paper"])
def test_system_energy_is_zero_at_the_assembled_rest_state_and_stays_there(params):
    """system.energy is relative to the start state (the preloaded assembly at rest), not negative at rest.

    The preloaded assembly is a static equilibrium, so with no input the state does not move
    and the energy output stays at 0 to rounding (the stored preload energy is the reference).
    """
    model = DriveModel(params)
    assert model.outputs()["system.energy"] == 0.0
    for _ in range(100):
        model.advance(1e-3)
    assert abs(model.outputs()["system.energy"]) < 1e-9 * max(1.0, abs(model.energy_reference))
