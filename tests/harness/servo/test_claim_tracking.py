"""Every preset x drive x loop the CLI offers tracks a standard move, or refuses with the reason.

The standard move: 1 rad in a trapezoid (1.5 rad/s, 6 rad/s^2, 0.92 s), then 0.3 s of hold.
Tracking means the table ends within 0.5 mrad (103 arcsec, a fraction of one degree of
the 24 r/min axis) of the target and never lags the reference by more than 0.1 rad.  The
``paper`` preset refuses: its STE amplitude of 1.54 mm (the paper's f_a = 1538 with l = 1 um)
swings the mesh force by about 15 kN, and the test checks the reason is given.
"""
import pytest

from harness.cosim.master import Master
from harness.servo.defaults import LOOPS, default_controller
from harness.experiments.matrix import cells_of
from harness.servo.drives import DRIVES, make_config
from harness.servo.loop import run_loop
from harness.servo.references import move_profile

TARGET = 1.0
HOLD = 0.3


@pytest.fixture(scope="module")
def master(plant_fmu):
    with Master(plant_fmu) as m:
        yield m


#: Every (drive, loop) the default servo runs (the -bc drives are semi-closed only).
CELLS = [(d, lp) for d, lp, _ in cells_of(list(DRIVES), list(LOOPS), ["industrial"])]

@pytest.mark.slow
@pytest.mark.parametrize("preset", ["iso6336", "custom"])
@pytest.mark.parametrize("drive, loop", CELLS)
def test_standard_move_is_tracked(master, preset, drive, loop):
    config = make_config(drive, loop, overrides={"preset": preset}, controller=default_controller(loop))
    ref = move_profile(0.0, TARGET, 0.0, 1.5, 6.0)
    stop = round(ref.duration + HOLD, 3)
    record = run_loop(master, config, ref, stop)
    lag = record["reference"] - record["table.angle"]
    assert abs(record["table.angle"][-1] - TARGET) < 5e-4, (preset, drive, loop, record["table.angle"][-1])
    assert abs(lag).max() < 0.1


@pytest.mark.parametrize("drive, loop", CELLS)
def test_the_paper_preset_refuses_with_its_reason(drive, loop):
    with pytest.raises(ValueError) as info:
        make_config(drive, loop, overrides={"preset": "paper"}, controller=default_controller(loop))
    text = str(info.value)
    assert "preset 'paper'" in text and "STE amplitude 1.54 mm" in text and "iso6336" in text
