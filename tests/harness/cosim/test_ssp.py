"""Every SSP the build writes runs in OMSimulator as shipped and stays a plain SSP (issue 19, section 2).

* Rule: no component's name is the first segment of one of its FMU's variable names.  OMSimulator
  resolves ``controller.controller.sampleTime`` wrongly when the controller component is named
  ``controller`` (checked earlier with OMSimulator built from source; it is not installable here).
* OMSimulator reads its master from an ``org.openmodelica`` annotation: a fixed-step master at
  the controller's sample time, the only step the controller accepts.
* The SSD still validates against the SSP 1.0 schema (fmpy's copy), and generic SSP tools that
  ignore the annotation run it: libcosim and ecos in test_fmu_controller.py and
  test_native_plant.py, fmpy's ``simulate_ssp`` here, which must equal libcosim.
"""
from __future__ import annotations

import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest

SSD = "{http://ssp-standard.org/SSP1/SystemStructureDescription}"
SSC = "{http://ssp-standard.org/SSP1/SystemStructureCommon}"
SSV = "{http://ssp-standard.org/SSP1/SystemStructureParameterValues}"
OMS = "{https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd}"


@pytest.fixture(scope="module")
def native_ssp(tmp_path_factory):
    from harness.cosim.native_plant import build_native_all

    return build_native_all(tmp_path_factory.mktemp("native-dist"))[2]


@pytest.fixture(scope="module", params=["pythonfmu", "native"])
def ssp(request):
    """Each SSP the build writes: ``python -m harness build`` writes these two."""
    return request.getfixturevalue("loop_ssp" if request.param == "pythonfmu" else "native_ssp")


def _value(node):
    kind, text = node.tag.rpartition("}")[2], node.get("value")
    return {"Real": float, "Integer": int, "Boolean": lambda v: v == "true"}.get(kind, str)(text)


def components(ssp: Path) -> dict[str, dict]:
    """Component name -> its FMU's variable names and its initialValues parameters."""
    with zipfile.ZipFile(ssp) as z:
        root = ET.fromstring(z.read("SystemStructure.ssd"))
        found = {}
        for comp in root.iter(f"{SSD}Component"):
            with zipfile.ZipFile(z.open(comp.get("source"))) as fmu:
                md = ET.fromstring(fmu.read("modelDescription.xml"))
            params = {p.get("name"): _value(next(iter(p))) for p in comp.iter(f"{SSV}Parameter")}
            found[comp.get("name")] = {"variables": [v.get("name") for v in md.iter("ScalarVariable")],
                                       "parameters": params}
    return found


def test_no_component_is_named_after_a_first_segment_of_its_variables(ssp):
    comps = components(ssp)
    assert len(comps) == 2
    for name, comp in comps.items():
        first_segments = {v.split(".")[0] for v in comp["variables"]}
        assert "controller" in first_segments or name == "plant"  # the rule has something to check
        assert name not in first_segments, f"{ssp.name}: component {name!r} is a prefix of its variables"


def test_the_rule_catches_the_old_controller_name():
    from harness.cosim.controller_fmu import CONTROLLER_COMPONENT
    from double_worm_drive.controller_interface import PARAMETERS

    assert "controller" in {p.name.split(".")[0] for p in PARAMETERS}  # why "controller" was wrong
    assert CONTROLLER_COMPONENT not in {p.name.split(".")[0] for p in PARAMETERS}


def test_omsimulator_annotation_asks_for_a_fixed_step_master_at_the_sample_time(ssp):
    with zipfile.ZipFile(ssp) as z:
        root = ET.fromstring(z.read("SystemStructure.ssd"))
    system = root.find(f"{SSD}System")
    annotations = [a for a in system.findall(f"{SSD}Annotations/{SSC}Annotation") if a.get("type") == "org.openmodelica"]
    assert len(annotations) == 1
    master = annotations[0].find(f"{OMS}Annotations/{OMS}SimulationInformation/{OMS}FixedStepMaster")
    assert master is not None and master.get("description") == "oms-ma"
    sample_time = components(ssp)["positionController"]["parameters"]["controller.sampleTime"]
    assert float(master.get("stepSize")) == sample_time
    assert components(ssp)["positionController"]["parameters"]["controller.kind"] == 2  # the industrial servo


def test_the_ssd_validates_against_the_ssp_schema(ssp):
    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(str(ssp), validate=True)  # raises on a schema violation
    assert [c.name for c in ssd.system.elements] == ["plant", "positionController"]


def test_fmpy_simulate_ssp_runs_the_native_ssp_as_libcosim(native_ssp):
    """fmpy's SSP master ignores the annotation; it applies a flat parameter set, so the SSD's is flattened."""
    from types import SimpleNamespace

    from fmpy.ssp.simulation import simulate_ssp

    from harness.cosim.build import LOOP_STEP
    from harness.cosim.interop import run_ssp_libcosim

    stop = 0.3
    flat = [SimpleNamespace(name=f"{comp}.{name}", value=value)
            for comp, c in components(native_ssp).items() for name, value in c["parameters"].items()]
    result = simulate_ssp(str(native_ssp), stop_time=stop, step_size=LOOP_STEP,
                          parameter_set=SimpleNamespace(parameters=flat))
    reference = run_ssp_libcosim(native_ssp, LOOP_STEP, stop, [("plant", "table.angle")])[("plant", "table.angle")]
    table = result["plant.table.angle"][:len(reference)]
    swing = np.ptp(reference)
    assert len(table) == len(reference) == round(stop / LOOP_STEP) and swing > 1e-3
    # bound as test_fmu_controller.py: 1e-9 of the swing (measured: 1.5e-13)
    assert np.max(np.abs(table - reference)) < 1e-9 * swing
