"""Issue 21, section 3: the native plant against forged states, huge steps and broken parameter values.

* A blob with a recomputed CRC was checked only for its parameters, inputs and ``n_chains``: with
  ``energy_reference = NaN`` the step returned OK and the outputs were NaN.  Every restored field is
  now checked against what the state's own parameters give (fs_model.check_state in
  double_worm_drive.c).  The forged values are found in the blob by the bits the Python model computes
  for them (``DriveModel``, bit-identical to the C setup by test_claim_setup_equality.py), not by an
  offset taken from the C struct.
* ``doStep(h = 1e10)`` would have taken years: refused by integrator.MAX_SUBSTEPS with the Python
  model's message, word for word.
* ``table.inertia = 1e308``, ``table.frictionStiffness = 1e308`` and ``worm.frictionStiffness = 5e-324``
  passed initialization and gave non-finite outputs: each fails fmi2ExitInitializationMode with the
  message of ``DriveModel`` for the same values.
"""
from __future__ import annotations

import math
import struct

import pytest

from tests.harness.cosim.test_native_plant import Driver, reseal

NAN = float("nan")


@pytest.fixture(scope="module")
def native_fmu(tmp_path_factory):
    from harness.cosim.native_plant import build_native_plant

    return build_native_plant(tmp_path_factory.mktemp("native-robust"))


@pytest.fixture
def driver(native_fmu):
    d = Driver(native_fmu)
    d.instantiate()
    yield d
    d.slave.fmi2FreeInstance(d.slave.component)
    d.close()


def _python_model(values=None):
    from double_worm_drive.model import DriveModel

    return DriveModel({**(values or {}), "solver.kernel": "python"})


def _python_error(values: dict) -> str:
    try:
        _python_model(values)
    except ValueError as exc:
        return str(exc)
    raise AssertionError(f"DriveModel({values}) did not fail")


def _blob_after_steps(d) -> bytes:
    d.start({})
    d.steps(0, 5)
    state = d.slave.getFMUstate()
    blob = bytes(d.slave.serializeFMUstate(state))
    d.slave.freeFMUstate(state)
    return blob


@pytest.mark.parametrize("field", ["energy_reference", "omega_max", "h"])
@pytest.mark.parametrize("forged", [NAN, 2.0, -0.0])
def test_a_forged_derived_field_is_refused_at_deserialization(driver, field, forged):
    blob = _blob_after_steps(driver)
    model = _python_model()
    value = {"energy_reference": model.energy_reference, "omega_max": model.omega_max, "h": model.h}[field]
    if forged == 2.0:
        forged = 2.0 * value
    packed = struct.pack("<d", value)
    # omega_max and h are also calculated parameters (solver.omegaMax, solver.step): forge each copy
    places = [i for i in range(156, len(blob) - 7) if blob[i:i + 8] == packed]
    assert places, f"{field} = {value!r} not found in the blob"
    for at in places:
        bad = reseal(blob[:at] + struct.pack("<d", forged) + blob[at + 8:])
        driver.refused("the state is not one this FMU wrote", driver.slave.deSerializeFMUstate, bad)
    state = driver.slave.deSerializeFMUstate(blob)  # the intact blob still restores
    driver.slave.setFMUstate(state)
    driver.slave.freeFMUstate(state)


def test_no_forged_double_of_the_blob_steps_ok_to_a_non_finite_output(driver):
    """Every 8-byte field of the payload set to NaN, resealed: refused, or a step that is not OK, or finite."""
    from fmpy.fmi1 import FMICallException

    blob = _blob_after_steps(driver)
    s = driver.slave
    accepted = refused = 0
    for at in range(156, len(blob) - 7, 8):
        bad = reseal(blob[:at] + struct.pack("<d", NAN) + blob[at + 8:])
        try:
            state = s.deSerializeFMUstate(bad)
        except FMICallException as exc:
            assert exc.status == 3
            refused += 1
            continue
        accepted += 1
        try:
            s.setFMUstate(state)
            t = s.getRealStatus(2) if hasattr(s, "getRealStatus") else 5e-3
            s.doStep(t, 1e-3)
        except FMICallException as exc:
            assert exc.status == 3
        else:
            outputs = driver.outputs()
            assert all(math.isfinite(y) for y in outputs), f"NaN at payload byte {at} stepped OK to {outputs}"
        finally:
            s.freeFMUstate(state)
    assert refused > 100, (refused, accepted)


def test_a_communication_step_beyond_max_substeps_is_refused_with_the_python_message(driver):
    from double_worm_drive.integrator import too_many_substeps_message
    from double_worm_drive.parameters import value_text

    driver.start({})
    model = _python_model()
    for step in (1e10, 1e300):
        driver.refused(f"doStep at t = {value_text(0.0)} s, step {value_text(step)} s: {too_many_substeps_message(model.h, step)}",
                       driver.slave.doStep, 0.0, step)
    driver.slave.doStep(0.0, 1e-3)  # the instance goes on


@pytest.mark.parametrize("values", [{"table.inertia": 1e308}, {"table.frictionStiffness": 1e308},
                                    {"worm.frictionStiffness": 5e-324}, {"motor.inertia": 1e-9},
                                    {"worm.meshStiffness": 1.5e20}])
def test_broken_values_fail_initialization_with_the_python_message(driver, values):
    driver.slave.setupExperiment(startTime=0.0)
    driver.slave.enterInitializationMode()
    for name, value in values.items():
        driver.set(name, value)
    driver.refused(f"fmi2ExitInitializationMode: invalid parameters: {_python_error(values)}",
                   driver.slave.exitInitializationMode)
