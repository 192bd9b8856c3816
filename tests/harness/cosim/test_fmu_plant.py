"""The built FMU: validation, default simulation, equality with the pure model, error statuses, state."""
import math
import sys

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from harness.cosim.master import Master, SimulationError
from double_worm_drive.signals import OUTPUTS
from double_worm_drive.model import DriveModel
from double_worm_drive.parameters import value_text

from tests.harness.cosim.test_claim_fmu_isolation import shipped_modules

REAL_OUTPUTS = [s.name for s in OUTPUTS]


def test_validate_fmu_reports_no_problems(plant_fmu):
    assert validate_fmu(str(plant_fmu)) == []


def test_model_description_declares_units_and_initial_unknowns(plant_fmu):
    from fmpy import read_model_description
    md = read_model_description(str(plant_fmu))
    reals = [v for v in md.modelVariables if v.type == "Real"]
    assert reals and all(v.unit for v in reals)
    assert {u.name for u in md.unitDefinitions} >= {"rad", "N.m", "N", "m"}
    unknowns = {u.variable.name for u in md.initialUnknowns}
    assert set(REAL_OUTPUTS) <= unknowns
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    assert not md.coSimulation.needsExecutionTool


def test_simulate_fmu_runs_the_defaults(plant_fmu):
    result = simulate_fmu(str(plant_fmu), stop_time=0.05, output_interval=1e-3)
    assert len(result) == 51 and result["time"][-1] == pytest.approx(0.05)
    for name in ("meshA.force", "meshB.force", "preload.force"):
        assert np.all(np.isfinite(result[name]))
    assert result["meshA.contact"][-1] == 1 and result["meshB.contact"][-1] == -1


def _profile(t, y):
    """A reversal with a table load step (an arbitrary but rich input history)."""
    ta = 3.0 * math.sin(2 * math.pi * 5 * t)
    return {"motorA.torque": max(ta, 0.0) + 0.2, "motorB.torque": min(ta, 0.0) - 0.2,
            "table.loadTorque": -50.0 if t > 0.02 else 0.0}


@pytest.mark.parametrize("kernel", ["compiled", "python"])
@pytest.mark.parametrize("params", [{}, {"drive.mode": 0, "mesh.backlash": 1e-5}, {"preset": "paper"}],
                         ids=["double", "single-backlash", "paper"])
def test_fmu_outputs_equal_the_pure_model(plant_fmu, params, kernel):
    """Both FMU kernels against the pure Python model, which this process runs itself."""
    with Master(plant_fmu) as master:
        fmu = master.run(0.05, 1e-3, _profile, parameters={**params, "solver.kernel": kernel})
        assert master.get(["solver.kernelInUse"])["solver.kernelInUse"].decode() == kernel
        ran = shipped_modules(master)
    # the FMU ran its own copy of the physics, not the model this test compares it with
    assert ran and sys.modules["double_worm_drive.model"] not in ran
    assert all(not m.__name__.startswith("double_worm_drive.") for m in ran)
    model = DriveModel({**params, "solver.kernel": "python"})
    for k, t in enumerate(fmu["time"]):
        out = model.outputs()
        for name in REAL_OUTPUTS:
            assert fmu[name][k] == pytest.approx(out[name], rel=1e-12, abs=1e-300), (name, t)
        if k + 1 < len(fmu):
            u = _profile(t, out)
            model.set_inputs(u["motorA.torque"], u["motorB.torque"], u["table.loadTorque"])
            model.advance(1e-3)


def test_calculated_parameters_report_the_preset_and_step_rule(plant_fmu):
    with Master(plant_fmu) as master:
        master.run(0.001, 1e-3, parameters={"preset": "paper"})
        calc = master.get(["mesh.meanStiffness", "mesh.equivalentMass", "solver.step", "worm.selfLocking",
                           "worm.forwardEfficiency"])
    model = DriveModel({"preset": "paper"})
    assert calc["mesh.meanStiffness"] == model.constants.k_m and calc["solver.step"] == model.h
    assert calc["worm.selfLocking"]
    # inclined-plane efficiency (Shigley's Mechanical Engineering Design, worm gearing): lambda = 3 deg,
    # mu = 0.06, alpha_n = 20 deg gives eta_WG = (cos a_n - mu tan l) / (cos a_n + mu cot l) ~ 0.45
    assert calc["worm.forwardEfficiency"] == pytest.approx(0.45, abs=0.01)


@pytest.mark.parametrize("name, value", [("gear.pinionInertia", -1.0), ("drive.mode", 3), ("preset", "nope"),
                                         ("worm.leadAngle", 1.0), ("worm.frictionCoefficient", -0.1)])
def test_bad_parameter_fails_initialization_with_a_message_naming_it(plant_fmu, name, value):
    with Master(plant_fmu) as master:
        with pytest.raises(SimulationError) as info:
            master.run(0.01, 1e-3, parameters={name: value})
        assert info.value.step is None
        assert any(name in m and "allowed" in m for m in info.value.messages), info.value.messages
        # the instance is still usable after reset: a good run follows
        assert len(master.run(0.002, 1e-3)) == 3


@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_non_finite_input_gives_discard_with_name_and_time_and_keeps_data(plant_fmu, bad):
    def inputs(t, y):
        return {"motorA.torque": bad if t >= 0.005 - 1e-12 else 0.1}

    with Master(plant_fmu) as master:
        with pytest.raises(SimulationError) as info:
            master.run(0.01, 1e-3, inputs)
    err = info.value
    assert err.step == 5 and err.time == pytest.approx(0.005)
    assert any("motorA.torque" in m and "0.005" in m for m in err.messages), err.messages
    assert len(err.partial) == 5 and np.all(np.isfinite(err.partial["table.angle"]))


def test_an_internal_step_beyond_the_stability_limit_is_refused_at_initialization(plant_fmu):
    """RK4's stability limit is |h omega| <= 2 sqrt(2); the modelDescription allows up to 0.01 s."""
    limit = 2 * math.sqrt(2) / DriveModel().omega_max
    with Master(plant_fmu) as master:
        with pytest.raises(SimulationError) as info:
            master.run(0.01, 1e-3, parameters={"solver.internalStep": 1e-3})
        assert info.value.step is None  # refused before any step
        text = " ".join(info.value.messages)
        assert "solver.internalStep" in text and "stability limit" in text and value_text(limit) in text


@pytest.mark.parametrize("kernel", ["compiled", "python"])
def test_divergence_is_discarded_with_an_explanation(plant_fmu, kernel):
    with Master(plant_fmu) as master:
        with pytest.raises(SimulationError) as info:
            master.run(0.01, 1e-3, parameters={"solver.kernel": kernel},
                       inputs=lambda t, y: {"motorA.torque": 1e200})
        assert any("diverged" in m for m in info.value.messages)
        assert np.all(np.isfinite(info.value.partial["table.angle"]))


def test_get_set_state_reproduces_the_trajectory_bit_for_bit(plant_fmu):
    with Master(plant_fmu) as master:
        s = master._slave
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        vr = [master.variables[n].valueReference for n in REAL_OUTPUTS if master.variables[n].type == "Real"]
        u = master.variables["motorA.torque"].valueReference
        h = 1e-3
        for k in range(10):
            s.setReal([u], [0.5 * math.sin(k)])
            s.doStep(k * h, h)
        state = s.getFMUstate()
        blob = s.serializeFMUstate(state)

        def run_from(k0):
            rows = []
            for k in range(k0, k0 + 10):
                s.setReal([u], [0.5 * math.sin(k)])
                s.doStep(k * h, h)
                rows.append(s.getReal(vr))
            return rows

        first = run_from(10)
        s.setFMUstate(state)
        second = run_from(10)
        s.setFMUstate(s.deSerializeFMUstate(blob))
        third = run_from(10)
        s.freeFMUstate(state)
        s.terminate()
    assert first == second == third


def test_the_default_fmu_steps_with_the_compiled_kernel(plant_fmu):
    with Master(plant_fmu) as master:
        master.run(0.002, 1e-3)
        assert master.get(["solver.kernelInUse"])["solver.kernelInUse"] == b"compiled"
        assert not [m for m in master.messages if "Python kernel" in m]


def test_without_a_compiler_the_fmu_runs_the_python_kernel_and_says_why(tmp_path, monkeypatch, capsys):
    from harness.cosim.build import build_plant

    monkeypatch.setenv("CC", str(tmp_path / "no-such-compiler"))
    fmu = build_plant(tmp_path / "out")
    assert "the compiled kernel was not built" in capsys.readouterr().err
    with Master(fmu) as master:
        master.run(0.002, 1e-3)  # auto
        assert master.get(["solver.kernelInUse"])["solver.kernelInUse"] == b"python"
        assert any("[warning]" in m and "Python kernel" in m for m in master.messages)
        with pytest.raises(SimulationError, match="solver.kernel = 'compiled'"):
            master.run(0.002, 1e-3, parameters={"solver.kernel": "compiled"})


_ILLEGAL_CALLS = r'''
import gc, sys
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
fmu = sys.argv[1]
md = read_model_description(fmu)
vr = {v.name: v.valueReference for v in md.modelVariables}
slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu), modelIdentifier="DoubleWormDrive", instanceName="x")
slave.instantiate(loggingOn=True)
slave.setupExperiment(startTime=0.0)
slave.enterInitializationMode()
slave.exitInitializationMode()
slave.setReal([vr["drive.mode"]], [0.5])             # a Real set on an Integer
value = slave.getReal([9999])[0]                     # an unknown value reference
assert value != value, value                         # NaN, never a plausible number
try:
    slave.doStep(0.0, 1e-3)                          # refused after the illegal calls
    print("NOT REFUSED")
except FMICallException as exc:
    print("REFUSED" if exc.status == 2 else f"STATUS {exc.status}")
slave.doStep(0.0, 1e-3)                              # the instance goes on
state = slave.getFMUstate()
blob = bytes(slave.serializeFMUstate(state))
bad = slave.deSerializeFMUstate(b"{not json" + blob[:20])
slave.setFMUstate(bad)                               # refused: the instance keeps its own state
try:
    slave.doStep(1e-3, 1e-3)
    print("CORRUPT STATE NOT REFUSED")
except FMICallException as exc:
    print("CORRUPT STATE REFUSED")
slave.fmi2FreeInstance(slave.component)
gc.collect()
print("SURVIVED")
'''


def test_illegal_calls_are_logged_refused_and_never_crash_the_host(plant_fmu, tmp_path):
    """pythonfmu 0.7's own accessors return fmi2Fatal here, and the host then segfaults at the next
    garbage collection (exit 139).  The slave's guarded accessors never raise: an error log, and the
    next doStep is refused.  Run in a subprocess that frees the instance and collects garbage."""
    import subprocess

    script = tmp_path / "illegal.py"
    script.write_text(_ILLEGAL_CALLS)
    done = subprocess.run([sys.executable, str(script), str(plant_fmu)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    verdicts = [line for line in done.stdout.splitlines() if not line.startswith("[")]
    assert verdicts == ["REFUSED", "CORRUPT STATE REFUSED", "SURVIVED"], done.stdout
    log = done.stdout  # fmpy prints the FMU's log messages
    assert "value reference 0 is drive.mode, a Integer" in log and "value reference 9999 is no variable" in log
    assert "corrupt serialized state" in log


def test_model_description_offers_the_display_units_rotary_table_users_read(plant_fmu):
    """deg and arcsec for angles, um for gaps and transmission errors (FMI 2.0 section 2.2.2)."""
    from fmpy import read_model_description

    md = read_model_description(str(plant_fmu))
    units = {u.name: {d.name: d.factor for d in u.displayUnits} for u in md.unitDefinitions}
    assert units["rad"]["deg"] == pytest.approx(180 / math.pi, rel=1e-15)
    assert units["rad"]["arcsec"] == pytest.approx(180 * 3600 / math.pi, rel=1e-15)
    assert units["m"]["um"] == pytest.approx(1e6)
    var = {v.name: v for v in md.modelVariables}
    assert var["table.angle"].displayUnit == "deg" and var["drive.te"].displayUnit == "arcsec"
    assert var["meshA.te"].displayUnit == "um" and var["mesh.backlash"].displayUnit == "um"


def test_model_description_has_the_default_experiment(plant_fmu):
    """FMI 2.0 section 2.2.5: 0 to 1 s at the 1 kHz servo rate (the native plant declares the same)."""
    from fmpy import read_model_description

    experiment = read_model_description(str(plant_fmu)).defaultExperiment
    assert experiment is not None
    assert (float(experiment.startTime), float(experiment.stopTime), float(experiment.stepSize)) == (0.0, 1.0, 1e-3)


def test_resources_ship_the_pythonfmu_runtime_without_its_build_tools(plant_fmu, controller_fmu, tmp_path):
    """No builder, csvbuilder, deploy or CLI in resources/; the shipped runtime imports by itself."""
    import subprocess
    import zipfile

    for fmu in (plant_fmu, controller_fmu):
        with zipfile.ZipFile(fmu) as z:
            names = z.namelist()
            z.extractall(tmp_path / fmu.stem)
        shipped = {n.rsplit("/", 1)[1] for n in names if n.startswith("resources/pythonfmu/")}
        assert not shipped & {"builder.py", "csvbuilder.py", "deploy.py", "__main__.py"}, shipped
        resources = tmp_path / fmu.stem / "resources"
        script = ("import sys; sys.path.insert(0, sys.argv[1]); import pythonfmu; "
                  "assert pythonfmu.__file__.startswith(sys.argv[1]), pythonfmu.__file__; "
                  "from pythonfmu import Fmi2Slave, Real, Integer, Boolean, String, DefaultExperiment; "
                  "from pythonfmu.enums import Fmi2Status, Fmi2Initial; print('ok')")
        done = subprocess.run([sys.executable, "-c", script, str(resources)], capture_output=True, text=True,
                              timeout=60)
        assert done.returncode == 0 and done.stdout.strip() == "ok", done.stderr
