"""Generate the C headers of the drive kernel from the Python sources of truth.

The compiled kernel (``drive_kernel.c``) reads its coefficients from a
``drive_constants`` struct and writes the outputs into an array; both must
match the Python model exactly, so neither is written by hand:

* ``drive_constants.h``: the struct, one field per field of
  :class:`~double_worm_drive.constants.DriveConstants` in the same order,
  the array bounds of the state layout, ``DIVERGENCE_BOUND`` of
  :mod:`~double_worm_drive.integrator` and the index of every output of
  :data:`~double_worm_drive.signals.OUTPUTS`;
* ``drive_parameters.h``: the parameter table
  :data:`~double_worm_drive.parameters.PARAMETERS` as a static const array
  (for a native FMU).

:func:`constants_fields` is the one description of the struct: the header
is written from it here, and :mod:`double_worm_drive.compiled` builds its
ctypes ``Structure`` from it.  The headers are generated at build time into
the build directory and never committed.  Standard library only.

Usage: ``python -m double_worm_drive.kernel.generate OUT_DIR``.
"""
from __future__ import annotations

import inspect
import re
import sys
from dataclasses import fields
from pathlib import Path

from double_worm_drive import constants, integrator, parameters, signals
from double_worm_drive.constants import DriveConstants
from double_worm_drive.layout import StateLayout

#: Largest number of STE harmonics: the presets give three amplitudes (mesh.ste1..3).
STE_MAX = 3
#: Largest number of coordinates: two compliant chains (the double drive).
MAX_COORDS = StateLayout(2, False).n_coords
#: Largest state vector and slip vector (table, worm A, worm B).
MAX_STATES = 2 * MAX_COORDS
MAX_SLIPS = 1 + 2

#: Named quantities that equations.outputs returns besides signals.OUTPUTS (the
#: ``out`` entries of equations.derivatives); the kernel's outputs array holds
#: them after the outputs, in this order.
DIAGNOSTICS = tuple(f"{name}{m}.{key}" for m in "AB" for name, key in
                    (("worm", "deflection"), ("mesh", "stiffness"), ("mesh", "phase"), ("mesh", "elasticDeflection")))

#: C type of each scalar annotation of DriveConstants (the annotations are strings).
_SCALAR_TYPES = {"bool": "int", "int": "int", "float": "double"}

#: The tuple fields and the struct members that hold them: (C type, member name, array length or None, note).
_TUPLE_FIELDS = {
    "ste_harmonics": (("int", "n_ste", None, "ste_harmonics: number of non-zero STE harmonics"),
                      ("double", "ste_order", STE_MAX, "ste_harmonics[i][0]: order n (an integer) [1]"),
                      ("double", "ste_amplitude", STE_MAX, "ste_harmonics[i][1]: amplitude [m]"),
                      ("double", "ste_phase", STE_MAX, "ste_harmonics[i][2]: phase [rad]")),
    "masses": (("double", "masses", MAX_COORDS, None),),
}

_SOURCES = ("{constants.py (DriveConstants), layout.py, integrator.py (DIVERGENCE_BOUND, PASSIVITY_*, MAX_*),\n"
            "   signals.py (OUTPUTS), parameters.py (PARAMETERS)}")


def constants_fields() -> list[tuple[str, str, str, int | None]]:
    """Members of the C ``drive_constants`` struct, in order: (dataclass field, C type, member, length).

    ``length`` is None for a scalar.  A field whose annotation has no C
    mapping raises ``TypeError``, so a new kind of field cannot be dropped
    silently from the kernel.
    """
    members = []
    for f in fields(DriveConstants):
        if f.name in _TUPLE_FIELDS:
            members += [(f.name, ctype, name, n) for ctype, name, n, _ in _TUPLE_FIELDS[f.name]]
        elif f.type in _SCALAR_TYPES:
            members.append((f.name, _SCALAR_TYPES[f.type], f.name, None))
        else:
            raise TypeError(f"DriveConstants.{f.name}: annotation {f.type!r} has no C type in generate.py")
    return members


def constants_signature() -> str:
    """One-line description of the struct layout; the compiled kernel reports it so a stale build is refused."""
    return " ".join(f"{ctype} {name}" + (f"[{n}]" if n else "") for _, ctype, name, n in constants_fields())


def _field_comments() -> dict[str, str]:
    """The ``#:`` comment of every DriveConstants field, from its source."""
    src = inspect.getsource(constants.DriveConstants)
    return {m.group(1): m.group(2).strip()
            for m in re.finditer(r"^\s+(\w+):\s*[\w.]+\s*#:\s*(.*)$", src, re.M)}


def macro_name(name: str) -> str:
    """C macro fragment of an FMI name: ``wormA.frictionForce`` -> ``WORM_A_FRICTION_FORCE``."""
    s = re.sub(r"(?<=[a-z0-9])(?=[A-Z])", "_", name)
    return re.sub(r"[^A-Za-z0-9]+", "_", s).upper()


def _c_comment(text: str) -> str:
    return text.replace("*/", "* /")


def _c_string(text: str | None) -> str:
    if text is None:
        return "NULL"
    out = []
    for ch in text:
        if ch in '"\\':
            out.append("\\" + ch)
        elif " " <= ch <= "~":
            out.append(ch)
        else:
            out += [f"\\{b:03o}" for b in ch.encode("utf-8")]
    return '"' + "".join(out) + '"'


def _c_double(value: float) -> str:
    """A C literal of exactly the same double (repr is the shortest round-tripping decimal)."""
    text = repr(float(value))
    if text in ("inf", "-inf", "nan"):
        raise ValueError(f"non-finite value {value!r} cannot be a C constant here")
    return text


def _banner(name: str) -> str:
    return (f"/* {name}: generated by double_worm_drive/kernel/generate.py from\n"
            f"   double_worm_drive/{_SOURCES}.\n"
            "   Do not edit: change the Python sources and regenerate. */\n")


def _unique_macros(prefix: str, names) -> list[str]:
    macros = [prefix + macro_name(n) for n in names]
    if len(set(macros)) != len(macros):
        raise ValueError(f"two names map to the same C macro under {prefix}")
    return macros


def constants_header() -> str:
    """Text of ``drive_constants.h``."""
    comments = _field_comments()
    for members in _TUPLE_FIELDS.values():
        comments.update({name: note for _, name, _, note in members if note})
    lines = [_banner("drive_constants.h"), "#ifndef DRIVE_CONSTANTS_H", "#define DRIVE_CONSTANTS_H", ""]
    lines += [
        f"#define DRIVE_STE_MAX {STE_MAX}",
        f"#define DRIVE_MAX_COORDS {MAX_COORDS}",
        f"#define DRIVE_MAX_STATES {MAX_STATES}",
        f"#define DRIVE_MAX_SLIPS {MAX_SLIPS}",
        "/* integrator.DIVERGENCE_BOUND: a state entry beyond this magnitude is divergence */",
        f"#define DIVERGENCE_BOUND {_c_double(integrator.DIVERGENCE_BOUND)}",
        "/* integrator.PASSIVITY_TOLERANCE and PASSIVITY_FLOOR [J]: the energy balance of a step */",
        f"#define PASSIVITY_TOLERANCE {_c_double(integrator.PASSIVITY_TOLERANCE)}",
        f"#define PASSIVITY_FLOOR {_c_double(integrator.PASSIVITY_FLOOR)}",
        "/* integrator.MAX_SUBSTEPS: most internal steps of one communication step */",
        f"#define MAX_SUBSTEPS {int(integrator.MAX_SUBSTEPS)}L",
        "/* integrator.MAX_STEP_RATE [1/s]: most internal steps per simulated second of a parameter set */",
        f"#define MAX_STEP_RATE {_c_double(integrator.MAX_STEP_RATE)}",
        "",
        "/* The array outputs() fills: signals.OUTPUTS in their order, then the",
        "   diagnostics equations.outputs also returns (kernel/generate.py DIAGNOSTICS). */",
        f"#define DRIVE_N_OUTPUTS {len(signals.OUTPUTS)}",
        f"#define DRIVE_N_DIAGNOSTICS {len(DIAGNOSTICS)}",
        "#define DRIVE_N_VALUES (DRIVE_N_OUTPUTS + DRIVE_N_DIAGNOSTICS)",
    ]
    names = [s.name for s in signals.OUTPUTS] + list(DIAGNOSTICS)
    notes = [f"{s.name} [{s.unit or '-'}] {s.kind}" for s in signals.OUTPUTS] + [f"{d} (diagnostic)" for d in DIAGNOSTICS]
    for i, (macro, note) in enumerate(zip(_unique_macros("DRIVE_OUT_", names), notes)):
        lines.append(f"#define {macro} {i}  /* {note} */")
    lines += ["", f"#define DRIVE_CONSTANTS_SIGNATURE {_c_string(constants_signature())}", "",
              "/* DriveConstants, field by field and in the same order (bool -> int). */",
              "typedef struct drive_constants {"]
    for field, ctype, name, n in constants_fields():
        decl = f"    {ctype} {name}" + (f"[{n}]" if n else "") + ";"
        note = comments.get(name, "")
        lines.append(f"{decl:<36}/* {_c_comment(note)} */" if note else decl)
    lines += ["} drive_constants;", "", "#endif /* DRIVE_CONSTANTS_H */", ""]
    return "\n".join(lines)


def parameters_header() -> str:
    """Text of ``drive_parameters.h``."""
    lines = [_banner("drive_parameters.h"), "#ifndef DRIVE_PARAMETERS_H", "#define DRIVE_PARAMETERS_H", "",
             "#include <stddef.h>", "",
             "typedef struct drive_parameter {",
             "    const char *name;            /* FMI name */",
             '    const char *kind;            /* "Real", "Integer", "Boolean" or "String" */',
             "    double default_value;        /* Real/Integer default, Boolean 0 or 1; 0 for String */",
             "    const char *default_string;  /* String default, else NULL */",
             "    int has_low, has_high;       /* whether low/high bound the value */",
             "    double low, high;",
             "    int low_open, high_open;     /* exclusive bounds */",
             "    const char *unit;",
             "    const char *choices;         /* allowed values separated by '|', or NULL */",
             "    const char *description;",
             "} drive_parameter;", "",
             f"#define DRIVE_N_PARAMETERS {len(parameters.PARAMETERS)}"]
    macros = _unique_macros("DRIVE_PARAM_", [s.name for s in parameters.PARAMETERS])
    lines += [f"#define {m} {i}" for i, m in enumerate(macros)]
    lines += ["", "static const drive_parameter drive_parameters[DRIVE_N_PARAMETERS] = {"]
    for s in parameters.PARAMETERS:
        if s.kind == "String":
            default, default_string = "0.0", _c_string(s.default)
        else:
            default, default_string = _c_double(float(s.default)), "NULL"
        choices = _c_string("|".join(str(c) for c in s.choices)) if s.choices else "NULL"
        lines.append(
            f"    {{{_c_string(s.name)}, {_c_string(s.kind)}, {default}, {default_string},\n"
            f"     {int(s.low is not None)}, {int(s.high is not None)}, "
            f"{_c_double(s.low or 0.0)}, {_c_double(s.high or 0.0)}, {int(s.low_open)}, {int(s.high_open)},\n"
            f"     {_c_string(s.unit)}, {choices},\n"
            f"     {_c_string(s.description)}}},")
    lines += ["};", "", "#endif /* DRIVE_PARAMETERS_H */", ""]
    return "\n".join(lines)


def write_headers(target_dir: Path) -> list[Path]:
    """Write ``drive_constants.h`` and ``drive_parameters.h`` into ``target_dir``; returns their paths."""
    target_dir = Path(target_dir)
    target_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for name, text in (("drive_constants.h", constants_header()), ("drive_parameters.h", parameters_header())):
        path = target_dir / name
        path.write_text(text, encoding="ascii")
        written.append(path)
    return written


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print("usage: python -m double_worm_drive.kernel.generate OUT_DIR", file=sys.stderr)
        return 2
    for path in write_headers(Path(args[0])):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
