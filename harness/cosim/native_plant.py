"""Native (plain C) ``DoubleWormDrive.fmu``, and ``RotaryTableLoop.ssp`` wiring it to the native controller.

The plant FMU is :mod:`harness.cosim.native_build`'s generic builder applied
to ``double_worm_drive/c/double_worm_drive.c``: the FMI plumbing
(``fmi2_slave.c``), the C setup (``c/drive_setup.c``: validation with
Python's messages, presets, constants, step rule, assembly, calculated
values) and the stepping kernel (``c/drive_kernel.c``).  Nothing of it
needs Python at run time.

It is a drop-in replacement for the pythonfmu plant of
:func:`harness.cosim.build.build_plant`: the same modelIdentifier, the same
variables in the same order from value reference 0 (pythonfmu's
registration order: parameters, inputs, outputs, calculated parameters),
with the same types, causality, variability, initial, units, starts,
ranges and descriptions, and the same ``<UnitDefinitions>`` and
``<InitialUnknowns>`` (both descriptions go through
:func:`harness.cosim.build.patch_model_description`).  What differs is
listed in :data:`DEVIATIONS`.

Every generated header is written here at build time from the Python
sources of truth and shipped in ``sources/``:

* ``double_worm_drive_variables.h`` (:func:`plant_header`): the values struct
  and the ``fs_variable`` table from ``parameters.PARAMETERS`` and
  ``signals.INPUTS/OUTPUTS/CALCULATED``, and the maps from the outputs and
  calculated parameters to the kernel's ``DRIVE_OUT_*`` and the setup's
  ``DRIVE_CALC_*`` indices;
* ``drive_constants.h``, ``drive_parameters.h`` (``kernel/generate.py``) and
  ``drive_setup_values.h`` (``kernel/generate_setup.py``).

Usage: ``python -m harness.cosim.native_plant [OUT_DIR]`` builds the native
plant, the native controller and the SSP into OUT_DIR (default
``dist/native``).
"""
from __future__ import annotations

import html
import re
import sys
import zipfile
from collections.abc import Sequence
from pathlib import Path
from xml.etree import ElementTree as ET

import double_worm_drive
from double_worm_drive.kernel import generate, generate_setup
from double_worm_drive.parameters import PARAMETERS
from double_worm_drive.signals import CALCULATED, INPUTS, OUTPUTS

from harness.cosim.build import (
    DEFAULT_EXPERIMENT,
    LOOP_REFERENCE,
    LOOP_STOP,
    _variable_meta,
    loop_configuration,
    patch_model_description,
)
from harness.cosim.native_build import (
    DEFAULT_NATIVE_OUT,
    GUID_PLACEHOLDER,
    WIN64_CC,
    NATIVE_SOURCES,
    PLUMBING,
    _c_comment,
    _c_string,
    _slave_attributes,
    add_capabilities,
    build_native_controller,
    build_native_fmu,
    win64_compiler,
)

#: The pythonfmu slave whose description, author, version and license the native plant repeats.
PLANT_SLAVE = Path(double_worm_drive.__file__).resolve().parent / "slaves" / "DoubleWormDrive.py"
PLANT_HEADER = "double_worm_drive_variables.h"
MODEL_IDENTIFIER = "DoubleWormDrive"

#: Where the native plant behaves differently from the pythonfmu plant (also in its documentation).
DEVIATIONS = (
    ("Refused calls return fmi2Error with an error log naming the cause; the pythonfmu plant logs the error, "
     "returns fmi2OK and refuses the next fmi2DoStep with fmi2Discard (pythonfmu 0.7 cannot return fmi2Error "
     "from Python)."),
    ("Invalid parameters (Python's message: name, value, allowed range) fail fmi2ExitInitializationMode; the "
     "instance stays in initialization mode and can be corrected."),
    ("solver.kernel = 'python' is refused: this FMU has only the compiled C kernel ('auto' and 'compiled' "
     "both step with it, solver.kernelInUse reads 'compiled'); the pythonfmu plant has the Python kernel."),
    ("A non-finite Real parameter or input is refused by fmi2SetReal itself; setting a parameter after "
     "initialization is refused (fmi2Error) instead of logged and ignored."),
    ("A diverging step, a non-finite input or a non-positive step returns fmi2Error with the state at the "
     "start of the step (pythonfmu: fmi2Discard after an error log)."),
    ("The serialized FMU state is the plumbing's binary image (fmi2_slave.h), not pythonfmu's JSON: states "
     "do not move between the two builds."),
)

_CTYPE = {"Real": "fmi2Real", "Integer": "fmi2Integer", "Boolean": "fmi2Boolean", "String": "char"}
_ENUM = {"Real": "FS_REAL", "Integer": "FS_INTEGER", "Boolean": "FS_BOOLEAN", "String": "FS_STRING",
         "parameter": "FS_PARAMETER", "input": "FS_INPUT", "output": "FS_OUTPUT",
         "calculatedParameter": "FS_CALCULATED_PARAMETER", "fixed": "FS_FIXED", "continuous": "FS_CONTINUOUS",
         "discrete": "FS_DISCRETE"}


# --- variables -----------------------------------------------------------------------------------

def plant_variables() -> list[dict]:
    """The plant FMU's variables in value-reference order: pythonfmu's registration order in the slave, from 0.

    Each row: name, type, causality, variability, initial, unit (None: no
    unit attribute), start (None: no start), description, vr, field (the C
    member name) and ``index``: the parameter's position in
    ``parameters.PARAMETERS``, the output's ``DRIVE_OUT_*`` macro, the
    calculated parameter's ``DRIVE_CALC_*`` macro (None for a String).
    """
    rows = []
    for i, spec in enumerate(PARAMETERS):
        rows.append({"name": spec.name, "type": spec.kind, "causality": "parameter", "variability": "fixed",
                     "initial": None, "start": spec.default, "index": i,
                     "description": f"[{spec.unit or '1'}] {spec.description} Range {spec.range_text()}."})
    for sig in INPUTS:
        rows.append({"name": sig.name, "type": "Real", "causality": "input", "variability": "continuous",
                     "initial": None, "start": 0.0, "index": None, "description": sig.description})
    for sig in OUTPUTS:
        rows.append({"name": sig.name, "type": sig.kind, "causality": "output",
                     "variability": "continuous" if sig.kind == "Real" else "discrete", "initial": "calculated",
                     "start": None, "index": "DRIVE_OUT_" + generate.macro_name(sig.name),
                     "description": sig.description})
    numeric = {s.name for s in generate_setup.numeric_calculated()}
    for sig in CALCULATED:
        rows.append({"name": sig.name, "type": sig.kind, "causality": "calculatedParameter", "variability": "fixed",
                     "initial": "calculated", "start": None,
                     "index": "DRIVE_CALC_" + generate.macro_name(sig.name) if sig.name in numeric else None,
                     "description": sig.description})
    meta = _variable_meta()
    for vr, row in enumerate(rows):
        row["vr"] = vr
        row["field"] = row["name"].replace(".", "_")
        row["unit"] = meta[row["name"]]["unit"] if row["type"] == "Real" else None
        if not re.fullmatch(r"[A-Za-z_]\w*", row["field"]):
            raise ValueError(f"variable name {row['name']!r} gives no C identifier")
    if len({r["field"] for r in rows}) != len(rows):
        raise ValueError("two plant variables map to the same C field")
    if [s.name for s in PARAMETERS] != [r["name"] for r in rows[:len(PARAMETERS)]]:
        raise AssertionError("the parameters must come first, in PARAMETERS order (their vr is the setup's index)")
    return rows


def _c_number(value) -> str:
    text = repr(float(value))
    if text in ("inf", "-inf", "nan"):
        raise ValueError(f"non-finite start {value!r}")
    return text


def plant_header(guid: str = GUID_PLACEHOLDER) -> str:
    """Text of ``double_worm_drive_variables.h``: values struct, fs_variable table, kernel and setup index maps."""
    rows = plant_variables()
    groups = {c: [r for r in rows if r["causality"] == c] for c in ("parameter", "input", "output",
                                                                    "calculatedParameter")}
    lines = ["/* Generated by harness/cosim/native_plant.py from double_worm_drive/parameters.py (PARAMETERS) and",
             " * double_worm_drive/signals.py (INPUTS, OUTPUTS, CALCULATED): do not edit.  The variables of the",
             " * native DoubleWormDrive.fmu in value-reference order, which is the pythonfmu plant's registration",
             " * order (parameters, inputs, outputs, calculated parameters, from 0). */",
             "#ifndef DOUBLE_WORM_DRIVE_VARIABLES_H", "#define DOUBLE_WORM_DRIVE_VARIABLES_H", "",
             "#include <stddef.h>", '#include "fmi2_slave.h"', '#include "drive_setup.h"', "",
             f'#define DWD_MODEL_IDENTIFIER "{MODEL_IDENTIFIER}"', f"#define DWD_GUID {_c_string(guid)}",
             f"#define DWD_N_VARIABLES {len(rows)}"]
    first = 0
    for key, name in (("parameter", "PARAMETERS"), ("input", "INPUTS"), ("output", "OUTPUTS"),
                      ("calculatedParameter", "CALCULATED")):
        lines += [f"#define DWD_FIRST_{name[:-1] if name != 'CALCULATED' else name} {first}",
                  f"#define DWD_N_{name} {len(groups[key])}"]
        first += len(groups[key])
    lines += ["", "/* The parameters are parameters.PARAMETERS in order: the vr of a parameter is its DRIVE_PARAM_*. */",
              "typedef char dwd_parameter_count_check[DWD_N_PARAMETERS == DRIVE_N_PARAMETERS ? 1 : -1];",
              "typedef char dwd_output_count_check[DWD_N_OUTPUTS == DRIVE_N_OUTPUTS ? 1 : -1];", "",
              "typedef struct {"]
    for r in rows:
        array = "[FS_STRING_MAX]" if r["type"] == "String" else ""
        lines.append(f"    {_CTYPE[r['type']]} {r['field']}{array}; /* {r['vr']}: {r['causality']} "
                     f"[{_c_comment(r['unit'] or '-')}] */")
    lines += ["} dwd_values;", "",
              "/* Hooks, defined in double_worm_drive.c. */",
              "static fmi2Status dwd_parameter_set(fs_instance *fi, const fs_variable *v, const void *value);",
              "static fmi2Status dwd_computed_get(fs_instance *fi, const fs_variable *v, void *value);", "",
              "static const fs_variable dwd_variables[DWD_N_VARIABLES] = {"]
    for r in rows:
        fields = [f".vr = {r['vr']}", f".name = {_c_string(r['name'])}", f".type = {_ENUM[r['type']]}",
                  f".causality = {_ENUM[r['causality']]}", f".variability = {_ENUM[r['variability']]}",
                  f".unit = {_c_string(r['unit'] or '1')}", f".offset = offsetof(dwd_values, {r['field']})"]
        if r["start"] is not None:
            if r["type"] == "String":
                fields.append(f".start_string = {_c_string(r['start'])}")
            else:
                fields.append(f".start = {_c_number(r['start'])}")
        # No ranges here: the C setup checks the parameters at exitInitializationMode with Python's messages.
        if r["causality"] == "parameter":
            fields.append(".set = dwd_parameter_set")
        elif r["causality"] in ("output", "calculatedParameter"):
            fields.append(".get = dwd_computed_get")
        lines.append("    {" + ", ".join(fields) + "},")
    lines += ["};", "",
              "/* Kernel outputs() index of output DWD_FIRST_OUTPUT + i (signals.OUTPUTS order). */",
              "static const int dwd_output_index[DWD_N_OUTPUTS] = {"]
    lines += [f"    {r['index']}, /* {r['name']} */" for r in groups["output"]]
    lines += ["};", "",
              "/* drive_setup_calculated() index of calculated parameter DWD_FIRST_CALCULATED + i; -1: a String the",
              " * FMU reports itself (solver.kernelInUse). */",
              "static const int dwd_calculated_index[DWD_N_CALCULATED] = {"]
    lines += [f"    {r['index'] if r['index'] is not None else -1}, /* {r['name']} */"
              for r in groups["calculatedParameter"]]
    lines += ["};", "", "#endif", ""]
    return "\n".join(lines)


# --- model description and documentation -------------------------------------------------------

def _start_text(row) -> str:
    """The start attribute as pythonfmu 0.7 writes it (Real: ``.16g``)."""
    value = row["start"]
    if row["type"] == "Real":
        text = f"{float(value):.16g}"
        if float(text) != float(value):
            raise ValueError(f"start of {row['name']} does not survive pythonfmu's .16g formatting")
        return text
    if row["type"] == "Boolean":
        return "true" if value else "false"
    return str(value)


def plant_model_description() -> str:
    """modelDescription.xml of the native plant with guid :data:`GUID_PLACEHOLDER` (SourceFiles: the builder)."""
    attrs = _slave_attributes(PLANT_SLAVE)
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": MODEL_IDENTIFIER, "guid": GUID_PLACEHOLDER,
        "description": attrs.get("description", "Double worm-gear anti-backlash rotary-table drive"),
        "author": attrs.get("author", ""), "version": attrs.get("version", ""), "license": attrs.get("license", ""),
        "generationTool": "double_worm_drive harness.cosim.native_plant (plain C, no Python)",
        "variableNamingConvention": "structured", "numberOfEventIndicators": "0"})
    add_capabilities(root, MODEL_IDENTIFIER)
    ET.SubElement(root, "DefaultExperiment", DEFAULT_EXPERIMENT)
    variables = ET.SubElement(root, "ModelVariables")
    outputs = []
    for index, r in enumerate(plant_variables(), start=1):
        sv = ET.SubElement(variables, "ScalarVariable", {
            "name": r["name"], "valueReference": str(r["vr"]), "description": r["description"],
            "causality": r["causality"], "variability": r["variability"],
            **({"initial": r["initial"]} if r["initial"] else {})})
        typ = ET.SubElement(sv, r["type"])
        if r["start"] is not None:
            typ.set("start", _start_text(r))
        if r["causality"] == "output":
            outputs.append(index)
    structure = ET.SubElement(root, "ModelStructure")
    out = ET.SubElement(structure, "Outputs")
    for index in outputs:
        ET.SubElement(out, "Unknown", index=str(index))
    return patch_model_description(ET.tostring(root, encoding="UTF-8"), _variable_meta()).decode("utf-8")


def plant_documentation() -> str:
    """documentation/index.html of the native plant: what it is, how it differs, its variables."""
    rows = "".join(
        f"<tr><td>{r['vr']}</td><td>{html.escape(r['name'])}</td><td>{r['causality']}</td><td>{r['type']}</td>"
        f"<td>{html.escape(r['unit'] or '')}</td>"
        f"<td>{'' if r['start'] is None else html.escape(_start_text(r))}</td>"
        f"<td>{html.escape(r['description'])}</td></tr>" for r in plant_variables())
    deviations = "".join(f"<li>{html.escape(d)}</li>" for d in DEVIATIONS)
    return ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>DoubleWormDrive</title></head><body>"
            "<h1>DoubleWormDrive FMU (native)</h1><p>Double worm-gear anti-backlash rotary-table drive, FMI 2.0 "
            "co-simulation, in plain C: no Python is needed in the host process. Two worm chains preloaded onto "
            "opposite flanks of one table gear, as a lumped torsional model with mesh stiffness variation, static "
            "transmission error, backlash, worm friction and preload; SI units throughout. The parameters are "
            "checked, the preset, constants, internal step and preloaded assembly computed at "
            "fmi2ExitInitializationMode, and every communication step is integrated with classical RK4 in whole "
            "internal steps; results are bit for bit those of the pythonfmu build of this FMU with "
            "solver.kernel = 'compiled' and of the pure Python model. The equations, presets and deviations from "
            "the paper (Nonlinear Dynamic Characteristics of a Double Worm Gear Anti-Backlash Drive Mechanism) are in the project's docs/model.md. The C sources (with their generated headers) are in "
            "sources/: rebuild them with any C99 compiler against the FMI 2.0 headers, with -ffp-contract=off "
            "and without -ffast-math, and link -lm.</p><p>Differences from the pythonfmu build:</p><ul>"
            + deviations + "</ul><table border='1'><tr><th>value reference</th><th>name</th><th>causality</th>"
            "<th>type</th><th>unit</th><th>start</th><th>meaning</th></tr>" + rows + "</table></body></html>")


def plant_generated_headers() -> dict[str, str]:
    """Every generated header the plant's sources include, by file name."""
    return {PLANT_HEADER: plant_header(), "drive_constants.h": generate.constants_header(),
            "drive_parameters.h": generate.parameters_header(),
            "drive_setup_values.h": generate_setup.setup_values_header()}


def plant_sources() -> list[Path]:
    """The hand-written C sources of the native plant (the generated headers come on top)."""
    return [*PLUMBING, NATIVE_SOURCES / "double_worm_drive.c",
            *(NATIVE_SOURCES / n for n in ("drive_kernel.c", "drive_kernel.h", "twin_math.h", "drive_setup.c",
                                                  "drive_setup.h"))]


# --- builders ----------------------------------------------------------------------------------------

def build_native_plant(out_dir: Path, extra_cflags: Sequence[str] = (), win64: bool | None = None) -> Path:
    """Build ``out_dir/DoubleWormDrive.fmu``, the plant in plain C; return its path."""
    return build_native_fmu(Path(out_dir) / "DoubleWormDrive.fmu", MODEL_IDENTIFIER, plant_model_description(),
                            plant_sources(), generated=plant_generated_headers(),
                            documentation=plant_documentation(), extra_cflags=extra_cflags, win64=win64)


def native_system_structure(plant_overrides: dict | None = None) -> str:
    """The SSD of :func:`harness.cosim.build.build_ssp` (the same loop), with ``plant_overrides`` on the plant."""
    from harness.cosim.controller_fmu import system_structure
    from harness.servo.fmu_parameters import parameters

    config = loop_configuration()
    return system_structure({**config.plant, **(plant_overrides or {})}, parameters(config, LOOP_REFERENCE),
                            LOOP_STOP)


def build_native_ssp(out_dir: Path, plant: Path, controller: Path, plant_overrides: dict | None = None,
                     name: str = "RotaryTableLoop.ssp") -> Path:
    """Write ``out_dir/RotaryTableLoop.ssp``: the SSD of the pythonfmu SSP and the native FMUs under resources/.

    ``plant_overrides`` (e.g. ``{"preset": "paper"}``) go into the plant's
    ``initialValues`` parameter set on top of the loop configuration's.
    """
    for fmu, identifier in ((plant, MODEL_IDENTIFIER), (controller, "PositionController")):
        with zipfile.ZipFile(fmu) as z:
            md = z.read("modelDescription.xml").decode("utf-8")
        if f'modelIdentifier="{identifier}"' not in md:
            raise ValueError(f"{fmu} is not a {identifier} FMU")
    target = Path(out_dir) / name
    target.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", native_system_structure(plant_overrides))
        z.write(plant, "resources/DoubleWormDrive.fmu")
        z.write(controller, "resources/PositionController.fmu")
    return target


def build_native_all(out_dir: Path = DEFAULT_NATIVE_OUT) -> list[Path]:
    """Native plant, native controller and the SSP of the closed loop in ``out_dir`` (meant to be dist/native/)."""
    out_dir = Path(out_dir)
    if win64_compiler() is None:
        sys.stderr.write(f"note: {WIN64_CC} not found, so the native FMUs get binaries/linux64 only "
                         "(for win64: apt-get install gcc-mingw-w64-x86-64)\n")
    plant = build_native_plant(out_dir)
    controller = build_native_controller(out_dir)
    return [plant, controller, build_native_ssp(out_dir, plant, controller)]


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    for path in build_native_all(Path(argv[0]) if argv else DEFAULT_NATIVE_OUT):
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
