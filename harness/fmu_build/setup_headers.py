"""Generate the C header of the native setup (``drive_setup.c``) from the Python sources of truth.

``drive_setup.c`` does in C what :class:`~double_worm_drive.model.DriveModel`
does at construction (validation, preset, constants, step choice, assembly)
and what :func:`~double_worm_drive.signals.calculated_values` returns.  The
parameters it reads and the calculated values it writes are not written by
hand; this module writes ``drive_setup_values.h`` with

* ``drive_value``: one parameter value with its Python type (Real/float,
  Integer/int, Boolean/bool, String/str), so that validation can print
  :func:`~double_worm_drive.parameters.value_text` of it as
  :meth:`ParamSpec.check <double_worm_drive.parameters.ParamSpec.check>` does;
* ``drive_parameters_values``: one ``drive_value`` member per parameter of
  :data:`~double_worm_drive.parameters.PARAMETERS`, in the table's order, named
  by :attr:`ParamSpec.attr <double_worm_drive.parameters.ParamSpec.attr>`
  (``gear.pinionTeeth`` -> ``gear_pinionTeeth``);
* ``drive_parameter_rules``: what ``drive_parameters.h`` (harness/fmu_build/kernel_headers.py)
  leaves out of each ``ParamSpec``: the Python type of the default, the
  choices with their types, and the member's offset;
* the index of every numeric calculated value of
  :data:`~double_worm_drive.signals.CALCULATED` (``DRIVE_CALC_*``).

The header is generated at build time into the build directory and never
committed (with ``drive_constants.h`` and ``drive_parameters.h`` of
:mod:`.kernel_headers`, which it includes).  Standard library only.

Usage: ``python -m harness.fmu_build.setup_headers OUT_DIR``.
"""
from __future__ import annotations

import re
import sys
from pathlib import Path

from double_worm_drive import parameters, signals
from harness.fmu_build.codegen import headers_main
from harness.fmu_build.kernel_headers import _c_comment, _c_string, _unique_macros

#: Bytes of a string value, NUL included (the native FMU plumbing's FS_STRING_MAX).
STRING_MAX = 256
#: Message buffer size that no message of drive_setup.c exceeds (a string value of
#: STRING_MAX - 1 bytes, the table's name, unit and range, and the text around them).
MESSAGE_MAX = 4096

#: drive_value.type of each Python type (bool before int: bool is an int subclass).
VALUE_TYPES = (("DRIVE_VALUE_REAL", float), ("DRIVE_VALUE_INTEGER", int), ("DRIVE_VALUE_BOOLEAN", bool),
               ("DRIVE_VALUE_STRING", str))

_SOURCES = "{parameters.py (PARAMETERS), signals.py (CALCULATED)}"
_C_IDENTIFIER = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def value_type(value) -> str:
    """The ``drive_value_type`` constant of a Python value's type."""
    for name, python_type in sorted(VALUE_TYPES, key=lambda t: t[1] is not bool):  # bool first: an int subclass
        if isinstance(value, python_type):
            return name
    raise TypeError(f"value {value!r} of type {type(value).__name__} has no drive_value type")


def value_type_code(value) -> int:
    """The number of :func:`value_type` in ``enum drive_value_type`` (its index in :data:`VALUE_TYPES`)."""
    return [name for name, _ in VALUE_TYPES].index(value_type(value))


def numeric_calculated() -> tuple[signals.Variable, ...]:
    """The calculated values drive_setup_calculated() writes: every CALCULATED signal but the Strings.

    A String calculated value (``solver.kernelInUse``) describes the host, not
    the drive: the native FMU reports it itself.
    """
    return tuple(s for s in signals.CALCULATED if s.kind != "String")


def string_calculated() -> tuple[signals.Variable, ...]:
    """The calculated values drive_setup.c leaves to the FMU (Strings)."""
    return tuple(s for s in signals.CALCULATED if s.kind == "String")


def values_signature() -> str:
    """One-line description of the parameter table and calculated values the C setup was built from.

    The compiled setup reports it (``drive_setup_values_signature``), so a
    library built from another ``PARAMETERS`` or ``CALCULATED`` is refused.
    """
    params = " ".join(f"{s.kind} {s.name}" for s in parameters.PARAMETERS)
    calc = " ".join(f"{s.kind} {s.name}" for s in numeric_calculated())
    return f"string_max {STRING_MAX} parameters {params} calculated {calc}"


def _rule(spec: parameters.ParamSpec, max_choices: int) -> str:
    if spec.choices:
        types = {value_type(c) for c in spec.choices}
        if len(types) != 1 or types.pop() not in ("DRIVE_VALUE_INTEGER", "DRIVE_VALUE_STRING"):
            raise TypeError(f"{spec.name}: choices must be all ints or all strings, not {spec.choices!r}")
        choice_type = value_type(spec.choices[0])
        if choice_type == "DRIVE_VALUE_INTEGER":
            if any(not -2**31 <= c < 2**31 for c in spec.choices):
                raise ValueError(f"{spec.name}: integer choices must fit a C int")
            ints = [str(c) for c in spec.choices]
            strings = ["NULL"] * len(spec.choices)
        else:
            ints = ["0"] * len(spec.choices)
            strings = [_c_string(c) for c in spec.choices]
        ints += ["0"] * (max_choices - len(ints))
        strings += ["NULL"] * (max_choices - len(strings))
    else:
        choice_type, ints, strings = "DRIVE_VALUE_REAL", ["0"] * max_choices, ["NULL"] * max_choices
    if spec.kind == "String" and not isinstance(spec.default, str):
        raise TypeError(f"{spec.name}: the default of a String parameter must be a str")
    if isinstance(spec.default, str) and len(spec.default.encode("utf-8")) >= STRING_MAX:
        raise ValueError(f"{spec.name}: a string default must be shorter than {STRING_MAX} bytes")
    return (f"    {{{value_type(spec.default)}, {len(spec.choices)}, {choice_type},\n"
            f"     {{{', '.join(ints)}}}, {{{', '.join(strings)}}},\n"
            f"     offsetof(drive_parameters_values, {spec.attr})}},  /* {_c_comment(spec.name)} */")


def setup_values_header() -> str:
    """Text of ``drive_setup_values.h``."""
    specs = parameters.PARAMETERS
    for s in specs:
        if not _C_IDENTIFIER.match(s.attr):
            raise ValueError(f"parameter {s.name}: {s.attr!r} is not a C identifier")
    if len({s.attr for s in specs}) != len(specs):
        raise ValueError("two parameters map to the same C member name")
    max_choices = max([len(s.choices) for s in specs] + [1])
    lines = [f"/* drive_setup_values.h: generated by harness/fmu_build/setup_headers.py from\n"
             f"   double_worm_drive/{_SOURCES}.\n"
             "   Do not edit: change the Python sources and regenerate. */\n",
             "#ifndef DRIVE_SETUP_VALUES_H", "#define DRIVE_SETUP_VALUES_H", "",
             "#include <stddef.h>", "", '#include "drive_parameters.h"', "",
             "/* Bytes of a string value, NUL included (fmi2_slave.h's FS_STRING_MAX). */",
             f"#define DRIVE_SETUP_STRING_MAX {STRING_MAX}",
             "/* A message buffer of this size never truncates a message of drive_setup.c. */",
             f"#define DRIVE_SETUP_MESSAGE_MAX {MESSAGE_MAX}",
             f"#define DRIVE_SETUP_MAX_CHOICES {max_choices}",
             "",
             "/* The Python type of a parameter value: float, int, bool or str (drive_value's member:",
             "   real; integer; integer, 0 (False) or 1 (True); string, UTF-8, NUL terminated). */",
             "enum drive_value_type {",
             *[f"    {name} = {i},  /* {python_type.__name__} */" for i, (name, python_type) in enumerate(VALUE_TYPES)],
             "};",
             "",
             "/* One parameter value as the Python dict holds it.  Flat (no pointers), so",
             "   that it can live in the native FMU's data and be copied. */",
             "typedef struct drive_value {",
             "    int type;                              /* enum drive_value_type */",
             "    int integer;                           /* DRIVE_VALUE_INTEGER and DRIVE_VALUE_BOOLEAN */",
             "    double real;                           /* DRIVE_VALUE_REAL */",
             "    char string[DRIVE_SETUP_STRING_MAX];   /* DRIVE_VALUE_STRING */",
             "} drive_value;",
             "",
             "/* parameters.PARAMETERS, one member per parameter in the table's order",
             "   (ParamSpec.attr: dots become underscores).  Member i is parameter",
             "   DRIVE_PARAM_* = i of drive_parameters.h. */",
             "typedef struct drive_parameters_values {"]
    for s in specs:
        decl = f"    drive_value {s.attr};"
        lines.append(f"{decl:<52}/* {_c_comment(s.name)} [{_c_comment(s.unit or '-')}] {s.kind} */")
    lines += ["} drive_parameters_values;", "",
              "/* What drive_parameters[i] (drive_parameters.h) leaves out of ParamSpec i. */",
              "typedef struct drive_parameter_rule {",
              "    int default_type;        /* drive_value_type of the Python default */",
              "    int n_choices;           /* 0: no choices */",
              "    int choice_type;         /* DRIVE_VALUE_INTEGER or DRIVE_VALUE_STRING (with choices) */",
              "    int choice_integer[DRIVE_SETUP_MAX_CHOICES];",
              "    const char *choice_string[DRIVE_SETUP_MAX_CHOICES];",
              "    size_t offset;           /* of the drive_value in drive_parameters_values */",
              "} drive_parameter_rule;", "",
              "static const drive_parameter_rule drive_parameter_rules[DRIVE_N_PARAMETERS] = {"]
    lines += [_rule(s, max_choices) for s in specs]
    lines += ["};", ""]
    calc = numeric_calculated()
    lines += ["/* signals.CALCULATED without its Strings (left to the FMU: "
              + (", ".join(s.name for s in string_calculated()) or "none") + "):",
              "   the entries of the array drive_setup_calculated() fills; a Boolean is",
              "   0.0 or 1.0, an Integer a whole number. */",
              f"#define DRIVE_N_CALCULATED {len(calc)}"]
    for i, (macro, s) in enumerate(zip(_unique_macros("DRIVE_CALC_", [s.name for s in calc]), calc)):
        lines.append(f"#define {macro} {i}  /* {_c_comment(s.name)} [{_c_comment(s.unit or '-')}] {s.kind} */")
    lines += ["", "/* FMI names of the calculated values, in DRIVE_CALC_* order. */",
              "static const char *const drive_calculated_names[DRIVE_N_CALCULATED] = {"]
    lines += [f"    {_c_string(s.name)}," for s in calc]
    lines += ["};", "",
              f"#define DRIVE_SETUP_VALUES_SIGNATURE {_c_string(values_signature())}", "",
              "#endif /* DRIVE_SETUP_VALUES_H */", ""]
    return "\n".join(lines)


def write_setup_headers(target_dir: Path) -> list[Path]:
    """Write ``drive_setup_values.h`` into ``target_dir``; returns its path in a list.

    It includes ``drive_parameters.h``: write that with
    :func:`.kernel_headers.write_headers` into the same directory.
    """
    target_dir = Path(target_dir)
    target_dir.mkdir(parents=True, exist_ok=True)
    path = target_dir / "drive_setup_values.h"
    path.write_text(setup_values_header(), encoding="ascii")
    return [path]


def main(argv: list[str] | None = None) -> int:
    """``python -m harness.fmu_build.setup_headers OUT_DIR``."""
    return headers_main(argv, "harness.fmu_build.setup_headers", write_setup_headers)


if __name__ == "__main__":
    sys.exit(main())
