"""Torque laws on the preloaded double drive (docs/model.md "Preload in motion", docs/results.md)."""
import math

import numpy as np
import pytest

from harness.servo.laws import DirectionSplit
from harness.servo.drives import make_config
from harness.experiments.positioning import iso230_test
from harness.experiments.tracking import reversal
from harness.units import ARCSEC_PER_RAD as ARCSEC
from harness.servo.loop import run_loop
from harness.servo.references import sequence
from harness.cosim.master import Master
from tests.double_worm_drive.runs import chain_compliance
from double_worm_drive.model import DriveModel


@pytest.fixture(scope="module")
def master(plant_fmu):
    with Master(plant_fmu) as m:
        yield m


def _move(master, config, target=2e-3):
    ref, reads = sequence([(target, 0.2)], 0.0, 0.05, 1.0)
    return run_loop(master, config, ref, round(math.ceil(reads[-1] / 1e-3) * 1e-3, 9)), target


def test_synchronized_pair_keeps_the_preload_through_a_move(master):
    rec, target = _move(master, make_config("double", "semi", controller="pid"))
    assert np.all(rec["meshA.contact"] == 1) and np.all(rec["meshB.contact"] == -1)
    assert np.max(rec["meshB.force"]) < -100.0  # never near separation
    assert abs(rec["table.angle"][-1] - target) * ARCSEC < 10.0  # and it did move there


def test_direction_split_does_not_move_the_self_locking_drive(master):
    """The trailing worm self-locks and its drag (mu) is below its breakaway (mu_s)."""
    config = make_config("double", "semi", controller="pid")
    worm_force = DriveModel(config.plant).outputs()["wormA.force"]
    config.law = DirectionSplit.for_plant(config.plant | DriveModel(config.plant).params, worm_force)
    rec, target = _move(master, config)
    # worm B never turns (its motor angle stays within a count-level creep), so the table only
    # deflects elastically against B's stuck chain and falls far short of the target
    assert abs(rec["motorB.angle"][-1] / config.total_ratio) < 0.01 * target
    assert abs(rec["table.angle"][-1] - target) > 0.5 * target


def test_friction_feed_forward_reduces_the_reversal_spike(master):
    plain = reversal(master, make_config("double", "semi", controller="pid"), "sine", cycles=2)[0]
    ff = reversal(master, make_config("double-ff", "semi", controller="pid"), "sine", cycles=2)[0]
    assert ff["reversal_spike_arcsec"] < 0.5 * plain["reversal_spike_arcsec"]
    assert ff["reversal_rms_arcsec"] < 0.5 * plain["reversal_rms_arcsec"]


# --- reversal value of the preloaded drive, semi-closed loop (docs/results.md) -------------------
# Two preloaded chains hold the table in parallel, so with both motors held at the target the
# table rests T_s c / 2 behind it on each side (c: one chain's compliance, as for the
# conventional drive) and B = 2 T_s c / 2 = T_s c, with no backlash term.  The worms' static
# friction is set equal to their sliding friction here: with the default mu_s > mu the motors
# stick-slip around the stop under a 1 kHz servo, which is a control effect reported in
# docs/results.md, not the mechanism's reversal value.
NO_STRIBECK = {"worm.staticFrictionCoefficient": 0.06}
ISO_TARGETS = np.radians([0.0, 1.3, 2.9])


def test_double_drive_semi_closed_iso_reversal_is_the_windup_alone(master):
    config = make_config("double", "semi", NO_STRIBECK, controller="pid")
    result, rec = iso230_test(master, config, ISO_TARGETS, runs=2, overrun=math.radians(0.5))
    t_s = DriveModel(config.plant, assemble=False).params["table.staticTorque"]
    windup = t_s * chain_compliance(config.plant) * ARCSEC
    assert abs(result["B"]) == pytest.approx(windup, rel=0.05)
    # no gap is open while the positions are held (the rapid traverses at the torque limit,
    # 2 x 10 N.m through 240:1, do exceed the 1237 N.m the preload holds, and the chains then
    # bear on one flank until the move ends: docs/results.md)
    t = rec["time"]
    moving = np.abs(np.gradient(rec["reference"], t)) > 0
    last_move = np.maximum.accumulate(np.where(moving, t, -np.inf))
    held = t - last_move > 0.05
    assert held.sum() > 1000  # over a second of holds checked
    assert np.all(rec["meshA.contact"][held] == 1) and np.all(rec["meshB.contact"][held] == -1)


def test_double_drive_semi_closed_reversal_vanishes_without_table_friction(master):
    config = make_config("double", "semi", {**NO_STRIBECK, "table.coulombTorque": 0.0, "table.staticTorque": 0.0}, controller="pid")
    result, _ = iso230_test(master, config, ISO_TARGETS, runs=2, overrun=math.radians(0.5))
    assert abs(result["B"]) < 0.05


def test_the_preload_takes_up_the_gap_that_the_conventional_drive_loses(master):
    """Like-for-like gaps (docs/results.md "Comparison matrix").

    Closed form: a conventional drive whose motor is positioned loses the dead
    band 2 b / r2 of its gear mesh on top of its gapless lost motion (15.2
    arcsec at b = 20 um).  The preloaded drive, assembled for the same
    gear-mesh preload at every gap, must lose less than a tenth of the dead
    band of its gap, at 20 um and at the default gap (188 um).
    """
    from harness.experiments.positioning import lost_motion

    def measured(drive):
        result, _ = lost_motion(master, make_config(drive, "semi", controller="pid"), [math.radians(30.0)], repeats=1)
        return result["lost_motion_arcsec"]

    model = DriveModel({}, assemble=False)
    def dead_band(b):
        return 2 * b / model.constants.r2 * ARCSEC

    lm = {d: measured(d) for d in ("single-b0", "single-b20", "double-b0", "double-b20", "double")}
    assert lm["single-b20"] - lm["single-b0"] == pytest.approx(dead_band(20e-6), rel=0.03), lm
    assert abs(lm["double-b20"] - lm["double-b0"]) < 0.1 * dead_band(20e-6), lm
    assert abs(lm["double"] - lm["double-b0"]) < 0.1 * dead_band(model.params["mesh.backlash"]), lm
