"""Lost motion and ISO 230-2 of the conventional drive against the analytic value (docs/results.md).

Semi-closed loop on motor A.  The final approach decelerates at 0.02 rad/s^2,
so the table's inertia needs 0.9 N.m, less than its friction: the drive flank
stays in contact and pushes the table until it sticks, and the chain then
holds the table at its breakaway torque T_s.  With the motor held at the
target the table therefore rests b / r_b2 + T_s / K behind it on each side, K
the table stiffness of the chain with the motor held and the worm sliding
(gear mesh, worm mesh and axial support in series), so

    lost motion = ISO 230-2 |B| = 2 b / r_b2 + 2 T_s / K.
"""
import math

import numpy as np
import pytest

from harness.servo.drives import make_config
from harness.experiments.positioning import iso230_test, lost_motion
from harness.units import ARCSEC_PER_RAD as ARCSEC
from harness.cosim.master import Master
from tests.double_worm_drive.runs import chain_compliance
from double_worm_drive.model import DriveModel


def analytic_lost_motion(params):
    """2 b / r_b2 + 2 T_s / K [arcsec] from the plant parameters (series springs, iso6336 preset)."""
    model = DriveModel(params, assemble=False)
    p = model.params
    return (2 * p["mesh.backlash"] / model.constants.r2 + 2 * p["table.staticTorque"] * chain_compliance(params)) * ARCSEC


@pytest.fixture(scope="module")
def master(plant_fmu):
    with Master(plant_fmu) as m:
        yield m


@pytest.mark.parametrize("drive", ["single-b5", "single-b0"])
def test_conventional_semi_closed_lost_motion_is_backlash_plus_windup(master, drive):
    config = make_config(drive, "semi", controller="pid")
    result, _ = lost_motion(master, config, [0.0], repeats=1)
    expected = analytic_lost_motion(config.plant)
    assert result["lost_motion_arcsec"] == pytest.approx(expected, rel=0.05)
    # the table lags the motor on both sides: + side offset positive, - side negative
    assert result["offsets_plus_side_arcsec"][0][0] > 0 > result["offsets_minus_side_arcsec"][0][0]


def test_conventional_semi_closed_iso230_reversal_value(master):
    config = make_config("single-b20", "semi", controller="pid")
    result, _ = iso230_test(master, config, np.radians([0.0, 1.3, 2.1, 3.7]), runs=2,
                            overrun=math.radians(0.5))
    expected = analytic_lost_motion(config.plant)
    assert result["B"] == pytest.approx(expected, rel=0.05)
    assert all(b < 0 for b in result["B_i"])  # x̄↑ < x̄↓: the table lags in both directions
    # the deterministic plant repeats itself: the run-to-run scatter is far below B
    assert max(result["s_up"] + result["s_down"]) < 0.01 * result["B"]


@pytest.mark.parametrize("drive, controller", [("single-b5", "pid"), ("single-b5", "industrial"),
                                               ("double", "industrial")])
def test_experiment_step_does_not_change_the_measured_lost_motion(master, drive, controller):
    """EXPERIMENT_STEP (31.25 us) against the plant's own accuracy rule (about 1.1e-5 s), within 1 %."""
    fast = lost_motion(master, make_config(drive, "semi", controller=controller), [0.0], repeats=1)[0]
    exact = lost_motion(master, make_config(drive, "semi", internal_step=0.0, controller=controller), [0.0],
                        repeats=1)[0]
    assert fast["lost_motion_arcsec"] == pytest.approx(exact["lost_motion_arcsec"], rel=0.01)


@pytest.mark.parametrize("experiment", ["lost_motion", "iso230_test"])
def test_reference_starts_at_the_table_rest_without_a_jump(master, experiment):
    """The table rests at 0: the reference starts there and moves with bounded acceleration (no step at t = 0)."""
    config = make_config("single-b0", "semi", controller="pid")
    if experiment == "lost_motion":
        _, record = lost_motion(master, config, [math.radians(30.0)], repeats=1)
    else:
        _, record = iso230_test(master, config, [math.radians(10.0)], runs=2)
    ref = record["reference"]
    assert ref[0] == 0.0
    # the fastest move (3 rad/s, 10 rad/s^2) changes the reference by at most v dt per 1 ms step
    assert np.max(np.abs(np.diff(ref))) <= 3.0 * config.step * (1 + 1e-9)


def test_run_status_marks_a_table_that_never_began_its_final_approach():
    """The jam criterion: a read farther from its target than the final approach (3 mrad = 618.79 arcsec)."""
    from harness.experiments.positioning import APPROACH, JAMMED, run_status

    limit = APPROACH * ARCSEC
    assert limit == pytest.approx(618.79, abs=0.01)  # 3e-3 rad x 206264.8 arcsec/rad
    assert run_status([[1.0, -2.0], [limit, 0.0]]) == {"status": "ok", "largest_miss_arcsec": limit,
                                                        "jam_limit_arcsec": limit}
    assert run_status([[1.0], [-1.001 * limit]])["status"] == JAMMED
    assert run_status([[float("nan")]])["status"] == JAMMED  # a read that is not a number is no position
    assert run_status([[700.0]], approach=4e-3)["status"] == "ok"  # the limit is the run's own approach


def test_a_table_held_by_its_bearing_is_jammed_and_a_free_one_is_not(master):
    """Lost motion at 10 deg with a breakaway torque no motor can overcome: the table stays at 0 (36000 arcsec)."""
    config = make_config("single-b5", "semi", step=1e-3, controller="pid")
    free, _ = lost_motion(master, config, [math.radians(10.0)], repeats=1)
    assert free["status"] == "ok" and free["largest_miss_arcsec"] < 100.0
    config.plant.update({"table.coulombTorque": 1e6, "table.staticTorque": 1e6})
    held, _ = lost_motion(master, config, [math.radians(10.0)], repeats=1)
    assert held["status"] == "jammed"
    assert held["largest_miss_arcsec"] == pytest.approx(36000.0, rel=0.01)
