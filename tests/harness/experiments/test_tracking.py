"""What the fully closed loop does at rest (hold_at_rest, harness/metrics.limit_cycle; docs/results.md).

Fully closed loop: P-PI cascade, position from the table encoder, velocity from the motor encoder,
both with integral action in the velocity loop.  A conventional drive with backlash then cannot rest
on a frictionless table: whenever the table drifts, the integrator must drive the motor across the
gap, the table is hit and overshoots — the classic backlash limit cycle.  The preloaded double drive
has no gap to cross.
"""

import numpy as np
import pytest

from harness.servo.drives import make_config
from harness.experiments.tracking import hold_at_rest
from harness.units import ARCSEC_PER_RAD as ARCSEC
from harness.cosim.master import Master
from harness.metrics.tracking import limit_cycle
from double_worm_drive.model import DriveModel

FREE_TABLE = {"table.coulombTorque": 0.0, "table.staticTorque": 0.0}


@pytest.fixture(scope="module")
def master(plant_fmu):
    with Master(plant_fmu) as m:
        yield m


def test_conventional_full_closed_loop_with_integral_hunts_in_its_backlash(master):
    config = make_config("single-b20", "full", FREE_TABLE, controller="cascade")
    result, rec = hold_at_rest(master, config)
    assert result["limit_cycle"], result
    assert 0.005 < result["period_s"] < 1.0 and result["amplitude_arcsec"] > 0.5
    # each cycle the table crosses the whole gap 2 b / r_b2 relative to the motor and strikes
    # both flanks (double-sided impacts)
    model = DriveModel(config.plant, assemble=False)
    gap = 2 * model.params["mesh.backlash"] / model.constants.r2 * ARCSEC
    late = rec["time"] > rec["time"][-1] - 1.0
    relative = (rec["table.angle"] - rec["motorA.angle"] / config.total_ratio)[late] * ARCSEC
    assert np.ptp(relative) > gap
    assert {-1.0, 0.0, 1.0} <= set(np.unique(rec["meshA.contact"][late]))
    # the motor oscillates with the table's period
    motor = rec["motorA.angle"][late] / config.total_ratio * ARCSEC
    assert limit_cycle(rec["time"][late], motor)["period_s"] == pytest.approx(result["period_s"], rel=0.1)


@pytest.mark.parametrize("overrides", [FREE_TABLE, {}], ids=["frictionless table", "default friction"])
def test_double_drive_full_closed_loop_rests_without_a_limit_cycle(master, overrides):
    config = make_config("double", "full", {"worm.staticFrictionCoefficient": 0.06, **overrides},
                         controller="cascade")
    result, rec = hold_at_rest(master, config)
    assert not result["limit_cycle"] and result["amplitude_arcsec"] < 0.05, result
    assert abs(result["mean_error_arcsec"]) < 0.1
    assert np.all(rec["meshA.contact"] == 1) and np.all(rec["meshB.contact"] == -1)
