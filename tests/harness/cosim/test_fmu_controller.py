"""PositionController.fmu and the RotaryTableLoop.ssp closed loop (build_fmu.py, harness/cosim/interop.py).

The SSP holds the plant, the controller (gains from the python-control design of the double
drive, semi-closed loop, synchronised-pair law) and a built-in 0.5 deg, 0.5 Hz sine reference.
The controller publishes its torques at the end of each step (one sample of computation delay,
no direct feedthrough), so the loop is the harness loop with ``LoopConfig.delay = 1``: the same
difference equations evaluated by different code (python-control state space against explicit
Tustin recursions), which differ only by floating-point rounding.  Measured: 3e-14 of the
swing over 1 s with a reversal.  The plant's friction switches are thresholds that a rounding
difference could in principle move by one step, so the tolerance is 1e-9 of the swing, five
orders above the rounding and far below anything a user would see (3e-6 arcsec).
ecos writes 6 decimals, so it must agree with libcosim to half a unit in the 6th decimal.
"""
import dataclasses
import math

import numpy as np
import pytest
from fmpy.validation import validate_fmu

from harness.cosim import build as build_fmu
from harness.servo.references import sine_reference
from harness.cosim.interop import libcosim_clock, run_ssp_ecos, run_ssp_libcosim
from harness.servo.loop import run_loop
from harness.cosim.master import Master, SimulationError

STOP = 1.0
STEP = 1e-3


@pytest.fixture(scope="module")
def harness_delayed(plant_fmu):
    config = dataclasses.replace(build_fmu.loop_configuration(), delay=1)
    assert config.step == build_fmu.LOOP_STEP and config.servo is not None  # the industrial servo at its clock
    sine = sine_reference(build_fmu.LOOP_REFERENCE["amplitude"], build_fmu.LOOP_REFERENCE["frequency"])
    with Master(plant_fmu) as master:
        return run_loop(master, config, libcosim_clock(sine, config.step), STOP)


@pytest.fixture(scope="module")
def libcosim_loop(loop_ssp):
    return run_ssp_libcosim(loop_ssp, build_fmu.LOOP_STEP, STOP, [("plant", "table.angle"), ("positionController", "motorA.torque"),
                                                   ("positionController", "motorB.torque")])


def test_controller_fmu_validates(controller_fmu):
    assert validate_fmu(str(controller_fmu)) == []


def test_ssp_loop_in_libcosim_equals_the_harness_loop(harness_delayed, libcosim_loop):
    table = libcosim_loop[("plant", "table.angle")]
    expected = harness_delayed["table.angle"][1:]
    swing = np.ptp(expected)
    assert swing > 0.99 * math.radians(0.5)  # the table did follow the sine through its reversal
    assert table.tobytes() == expected.tobytes()  # bit for bit: the same servo and plant code, the same clock
    # the torques the controller published at t_k are those the harness applies over [t_k, t_k+1)
    torque = libcosim_loop[("positionController", "motorA.torque")]
    assert torque.tobytes() == harness_delayed["motorA.torque"][1:].tobytes()


def test_ssp_loop_in_ecos_equals_libcosim_to_six_decimals(loop_ssp, libcosim_loop):
    stop = 0.3  # ecos runs the same loop; a shorter run keeps the suite fast
    n = int(round(stop / build_fmu.LOOP_STEP))
    outputs = [("plant", "table.angle"), ("positionController", "motorA.torque")]
    ecos = run_ssp_ecos(loop_ssp, build_fmu.LOOP_STEP, stop, outputs)
    for key in outputs:
        ref = libcosim_loop[key][:n]
        assert np.all(np.abs(ecos[key] - ref) <= 0.5e-6 + 1e-12 * np.abs(ref)), key


def _run_controller(fmu, params, inputs=None, step=STEP, n=3):
    with Master(fmu) as m:
        return m.run(n * step, step, (lambda t, y: inputs) if inputs else None, parameters=params)


@pytest.mark.parametrize("name,value", [("controller.sampleTime", 0.0), ("law.kind", 7), ("pid.kp", -1.0),
                                        ("drive.totalRatio", float("nan"))])
def test_bad_parameters_fail_initialization_naming_the_parameter(controller_fmu, name, value):
    with pytest.raises(SimulationError) as info:
        _run_controller(controller_fmu, {name: value})
    assert name in str(info.value)


def test_step_other_than_the_sample_time_and_nan_input_are_refused(controller_fmu):
    with pytest.raises(SimulationError) as info:
        _run_controller(controller_fmu, {"controller.sampleTime": 1e-3}, step=2e-3)
    assert "sampleTime" in str(info.value) and info.value.step == 0
    with pytest.raises(SimulationError) as info:
        _run_controller(controller_fmu, {}, inputs={"table.angle": float("nan")})
    assert "table.angle" in str(info.value)
