"""Torque laws on the preloaded double drive (docs/model.md "Preload in motion", docs/results.md)."""
import math

import numpy as np
import pytest

from harness.distribution import DirectionSplit
from harness.drives import make_config
from harness.experiments import ARCSEC, reversal
from harness.loop import run_loop, sequence
from harness.master import Master
from wormdrive_model import DriveModel


@pytest.fixture(scope="module")
def master(plant_fmu):
    with Master(plant_fmu) as m:
        yield m


def _move(master, config, target=2e-3):
    ref, reads = sequence([(target, 0.2)], 0.0, 0.05, 1.0)
    return run_loop(master, config, ref, round(math.ceil(reads[-1] / 1e-3) * 1e-3, 9)), target


def test_synchronized_pair_keeps_the_preload_through_a_move(master):
    rec, target = _move(master, make_config("double", "semi"))
    assert np.all(rec["meshA.contact"] == 1) and np.all(rec["meshB.contact"] == -1)
    assert np.max(rec["meshB.force"]) < -100.0  # never near separation
    assert abs(rec["table.angle"][-1] - target) * ARCSEC < 10.0  # and it did move there


def test_direction_split_does_not_move_the_self_locking_drive(master):
    """The trailing worm self-locks and its drag (mu) is below its breakaway (mu_s)."""
    config = make_config("double", "semi")
    worm_force = DriveModel(config.plant).outputs()["wormA.force"]
    config.law = DirectionSplit.for_plant(config.plant | DriveModel(config.plant).params, worm_force)
    rec, target = _move(master, config)
    # worm B never turns (its motor angle stays within a count-level creep), so the table only
    # deflects elastically against B's stuck chain and falls far short of the target
    assert abs(rec["motorB.angle"][-1] / config.total_ratio) < 0.01 * target
    assert abs(rec["table.angle"][-1] - target) > 0.5 * target


def test_friction_feed_forward_reduces_the_reversal_spike(master):
    plain = reversal(master, make_config("double", "semi"), "sine", cycles=1)[0]
    ff = reversal(master, make_config("double-ff", "semi"), "sine", cycles=1)[0]
    assert ff["spike_max_arcsec"] < 0.5 * plain["spike_max_arcsec"]
    assert ff["rms_error_arcsec"] < 0.5 * plain["rms_error_arcsec"]
