"""Both pythonfmu FMUs run in a host that has fmpy and nothing of this project (issue 19, section 1).

A user's host is not this project's venv.  The test makes a fresh venv (``python -m venv``, no
system site-packages) with fmpy from PyPI and nothing else, and runs each pythonfmu FMU there in
a subprocess:

* the FMU gives the outputs of the native FMU, bit for bit (the native FMU runs in this venv with
  the same script): the plant with both motor torques and a table load, the controller on moving
  plant angles;
* every module loaded whose name belongs to the project (the slave, the physics package, the
  pythonfmu runtime the FMU ships) comes from the FMU's extracted folder;
* no build-time module (header generators, compiler driver) is loaded, and none is shipped.

Before the fix, the plant FMU logged ``No module named 'double_worm_drive'`` in such a host
(``kernel/generate.py`` imported the untagged package at run time) and output NaN.

The script below is the subprocess; it leaves by ``os._exit`` (pythonfmu 0.7's exit-time
use-after-free, see test_native_controller.py).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import venv
import zipfile
from pathlib import Path

import pytest

STEP = 1e-3

RUNNER = r'''
import json, os, sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

spec = json.loads(open(sys.argv[1]).read())
md = read_model_description(spec["fmu"])
var = {v.name: v for v in md.modelVariables}
unzipdir = extract(spec["fmu"])
slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="bare")
slave.instantiate(loggingOn=False)
slave.setupExperiment(startTime=0.0)
slave.enterInitializationMode()
for name, value in spec["parameters"].items():
    v = var[name]
    if v.type == "Real":
        slave.setReal([v.valueReference], [float(value)])
    elif v.type == "Integer":
        slave.setInteger([v.valueReference], [int(value)])
    else:
        slave.setString([v.valueReference], [value])
slave.exitInitializationMode()
reals = [n for n in spec["outputs"] if var[n].type == "Real"]
ints = [n for n in spec["outputs"] if var[n].type == "Integer"]
rows = []
h, n = spec["step"], spec["steps"]
for k in range(n):
    t = k * h
    for name, values in spec["inputs"].items():
        slave.setReal([var[name].valueReference], [values[k]])
    slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    y = slave.getReal([var[n].valueReference for n in reals])
    rows.append([float(v).hex() for v in y] + [str(v) for v in slave.getInteger([var[n].valueReference for n in ints])])
kernel = None
if "solver.kernelInUse" in var:
    kernel = slave.getString([var["solver.kernelInUse"].valueReference])[0].decode()
slave.terminate()
modules = {name: getattr(m, "__file__", None) for name, m in list(sys.modules.items())
           if name.split(".")[0].startswith(tuple(spec["project_modules"]))}
result = {"columns": reals + ints, "rows": rows, "kernel": kernel, "unzipdir": os.path.realpath(unzipdir),
          "modules": modules, "sys_path": sys.path}
with open(sys.argv[2], "w") as f:
    json.dump(result, f)
sys.stdout.flush()
os._exit(0)
'''

#: Top-level module names that belong to the project or that an FMU ships (its pythonfmu runtime).
PROJECT_MODULES = ("double_worm_drive", "DoubleWormDrive", "PositionController", "harness", "pythonfmu")
#: Build-time modules: none may be loaded by a running FMU.
BUILD_TIME = ("kernel_headers", "setup_headers", "toolchain", "setup_binding", "codegen", "generate", "generate_setup")


@pytest.fixture(scope="module")
def bare_python(tmp_path_factory) -> Path:
    """The interpreter of a fresh venv holding fmpy (this session's version) and nothing of the project."""
    import fmpy

    folder = tmp_path_factory.mktemp("bare-venv")
    venv.EnvBuilder(with_pip=True, system_site_packages=False, clear=True).create(folder)
    python = folder / "bin" / "python"
    install = subprocess.run([str(python), "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
                              f"fmpy=={fmpy.__version__}"], capture_output=True, text=True, timeout=600)
    if install.returncode != 0:
        pytest.skip(f"cannot install fmpy into a fresh venv: {install.stderr.strip().splitlines()[-1:]}")
    probe = subprocess.run([str(python), "-c", "import double_worm_drive"], capture_output=True, text=True)
    assert probe.returncode != 0, "the bare venv must not see the project"
    return python


def run(python: Path, fmu: Path, spec: dict, tmp_path: Path, name: str) -> dict:
    script, spec_file, out = tmp_path / "runner.py", tmp_path / f"{name}.json", tmp_path / f"{name}.out.json"
    script.write_text(RUNNER)
    spec_file.write_text(json.dumps({**spec, "fmu": str(fmu), "project_modules": list(PROJECT_MODULES)}))
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    done = subprocess.run([str(python), str(script), str(spec_file), str(out)], capture_output=True, text=True,
                          timeout=600, env=env, cwd=tmp_path)
    assert done.returncode == 0, f"{name}: exit {done.returncode}\n{done.stdout}\n{done.stderr}"
    return json.loads(out.read_text())


def assert_runs_only_what_it_ships(result: dict, fmu: Path) -> None:
    resources = Path(result["unzipdir"]) / "resources"
    modules = result["modules"]
    assert any(name.startswith(("DoubleWormDrive_", "PositionController_")) for name in modules), modules
    outside = {name: f for name, f in modules.items()
               if f is None or not Path(os.path.realpath(f)).is_relative_to(resources)}
    assert not outside, f"modules loaded from outside {resources}: {outside}"
    build_time = [name for name in modules if name.rpartition(".")[2] in BUILD_TIME]
    assert not build_time, f"build-time modules loaded at run time: {build_time}"
    with zipfile.ZipFile(fmu) as z:
        shipped = [n for n in z.namelist() if n.endswith(".py") and Path(n).stem in BUILD_TIME]
    assert not shipped, f"build-time modules shipped: {shipped}"


def plant_spec(steps: int = 1000) -> dict:
    """1 s at 1 ms: both motor torques (reversed at 0.5 s) and a table load from 0.25 s."""
    from double_worm_drive.signals import OUTPUTS

    torque_a = [6.0 if k < steps // 2 else -6.0 for k in range(steps)]
    torque_b = [4.0 if k < steps // 2 else -5.0 for k in range(steps)]
    load = [0.0 if k < steps // 4 else 400.0 for k in range(steps)]
    return {"parameters": {}, "step": STEP, "steps": steps, "outputs": [s.name for s in OUTPUTS],
            "inputs": {"motorA.torque": torque_a, "motorB.torque": torque_b, "table.loadTorque": load}}


def controller_spec(steps: int = 400) -> dict:
    """The SSP's controller parameters (built-in sine) on plant angles that lag and ripple."""
    import math

    from harness.cosim.build import LOOP_REFERENCE, loop_configuration
    from harness.servo.fmu_parameters import parameters
    from double_worm_drive.controller_interface import OUTPUTS

    config = loop_configuration()
    step = config.step  # the servo clock
    table = [0.6 * LOOP_REFERENCE["amplitude"] * math.sin(2 * math.pi * 0.5 * k * step - 0.2) for k in range(steps)]
    motor_a = [config.total_ratio * a + 1e-3 * math.sin(0.37 * k) for k, a in enumerate(table)]
    motor_b = [config.total_ratio * a - 1e-3 * math.cos(0.23 * k) for k, a in enumerate(table)]
    return {"parameters": parameters(config, LOOP_REFERENCE), "step": step, "steps": steps,
            "outputs": [v.name for v in OUTPUTS],
            "inputs": {"motorA.angle": motor_a, "motorB.angle": motor_b, "table.angle": table}}


@pytest.fixture(scope="module")
def native_dist(tmp_path_factory):
    from harness.cosim.native_build import build_native_controller
    from harness.cosim.native_plant import build_native_plant

    out = tmp_path_factory.mktemp("native")
    return {"plant": build_native_plant(out), "controller": build_native_controller(out)}


def test_the_plant_fmu_runs_in_a_bare_venv_as_the_native_fmu(bare_python, plant_fmu, native_dist, tmp_path):
    spec = plant_spec()
    bare = run(bare_python, plant_fmu, spec, tmp_path, "pythonfmu")
    native = run(Path(sys.executable), native_dist["plant"], spec, tmp_path, "native")
    assert bare["kernel"] == "compiled"  # the library the FMU ships loads from its folder
    assert bare["columns"] == native["columns"]
    table = bare["columns"].index("table.angle")
    assert len({row[table] for row in native["rows"]}) > 100  # the table moved
    assert bare["rows"] == native["rows"]  # bit for bit (hex floats), every output, every step
    assert_runs_only_what_it_ships(bare, plant_fmu)


def test_the_plant_fmu_steps_its_python_kernel_in_a_bare_venv(bare_python, plant_fmu, native_dist, tmp_path):
    spec = {**plant_spec(200), "parameters": {"solver.kernel": "python"}}
    bare = run(bare_python, plant_fmu, spec, tmp_path, "pythonfmu-python")
    native = run(Path(sys.executable), native_dist["plant"], plant_spec(200), tmp_path, "native-200")
    assert bare["kernel"] == "python"
    if sys.version_info >= (3, 12):  # compensated float sums: energy bounded, not equal (docs/architecture.md)
        energy = bare["columns"].index("system.energy")
        for result in (bare, native):
            result["rows"] = [r[:energy] + r[energy + 1:] for r in result["rows"]]
    assert bare["rows"] == native["rows"]  # the Python kernel equals the C kernel bit for bit
    assert_runs_only_what_it_ships(bare, plant_fmu)


def test_the_controller_fmu_runs_in_a_bare_venv_as_the_native_fmu(bare_python, controller_fmu, native_dist,
                                                                   tmp_path):
    spec = controller_spec()
    bare = run(bare_python, controller_fmu, spec, tmp_path, "pythonfmu")
    native = run(Path(sys.executable), native_dist["controller"], spec, tmp_path, "native")
    torque = bare["columns"].index("motorA.torque")
    assert len({row[torque] for row in native["rows"]}) > 50
    assert bare["rows"] == native["rows"]
    assert_runs_only_what_it_ships(bare, controller_fmu)
