"""The plant FMU gives the same trajectory in fmpy, libcosim and the native ecos CLI (harness/cosim/interop.py).

Scenario: both motors at +8 N.m, reversed to -8 N.m at 50 ms, open loop: the table swings one
way, then the other, and with no synchronising loop the meshes change flanks (the trailing-chain
effect of docs/model.md), so contact switching, friction and the worms' self-locking are all in
the comparison.  1 ms communication step, 0.1 s.
fmpy and libcosim call the same FMU binary with the same inputs at the same points: the results
must be identical to the bit.  ecos writes its CSV with 6 decimals, so it must agree to half a
unit in the 6th decimal.
"""
import numpy as np
import pytest

from harness.cosim.interop import Scenario, run_ecos, run_fmpy, run_libcosim

SCENARIO = Scenario(events=((0.0, {"motorA.torque": 8.0, "motorB.torque": 8.0}),
                            (0.05, {"motorA.torque": -8.0, "motorB.torque": -8.0})), step=1e-3, stop=0.1)
OUTPUTS = ["table.angle", "table.speed", "motorA.angle", "motorB.angle", "meshA.force", "meshB.force",
           "drive.te", "wormA.force"]


@pytest.fixture(scope="module")
def reference(plant_fmu):
    return run_fmpy(plant_fmu, SCENARIO, OUTPUTS)


def test_the_scenario_exercises_a_reversal(reference):
    speed = reference["table.speed"]
    assert speed[40] > 0 > speed[-1]  # the table moved one way, then the other
    for mesh in ("meshA.force", "meshB.force"):  # and each mesh bore on both flanks
        assert reference[mesh].max() > 100 and reference[mesh].min() < -100


def test_libcosim_equals_fmpy_bit_for_bit(plant_fmu, reference):
    other = run_libcosim(plant_fmu, SCENARIO, OUTPUTS)
    for name in OUTPUTS:
        np.testing.assert_array_equal(other[name], reference[name], err_msg=name)


def test_ecos_cli_equals_fmpy_to_its_six_decimals(plant_fmu, reference):
    other = run_ecos(plant_fmu, SCENARIO, OUTPUTS)
    for name in OUTPUTS:
        bound = 0.5e-6 + 1e-12 * np.abs(reference[name])
        assert np.all(np.abs(other[name] - reference[name]) <= bound), name
