"""What Python and the compiled kernel share at run time: the ``drive_constants`` members and the array bounds.

:func:`constants_fields` is the one description of the C struct: the
generator (``harness.fmu_build.kernel_headers``, build time) writes ``drive_constants.h`` from
it, and :mod:`..compiled` (run time) builds its ctypes ``Structure`` from it
and checks a loaded library against :func:`constants_signature`.  This
module is what an FMU imports of the kernel at run time; the generator, the
compiler driver (``harness.fmu_build.toolchain``) and the headers' text are build-time
code and are not shipped in the pythonfmu FMU.  Standard library only.
"""
from __future__ import annotations

from dataclasses import fields

from ..constants import DriveConstants
from ..layout import StateLayout

__all__ = ["STE_MAX", "MAX_COORDS", "MAX_STATES", "MAX_SLIPS", "DIAGNOSTICS", "constants_fields",
           "constants_signature"]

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
SCALAR_TYPES = {"bool": "int", "int": "int", "float": "double"}

#: The tuple fields and the struct members that hold them: (C type, member name, array length or None, note).
TUPLE_FIELDS = {
    "ste_harmonics": (("int", "n_ste", None, "ste_harmonics: number of non-zero STE harmonics"),
                      ("double", "ste_order", STE_MAX, "ste_harmonics[i][0]: order n (an integer) [1]"),
                      ("double", "ste_amplitude", STE_MAX, "ste_harmonics[i][1]: amplitude [m]"),
                      ("double", "ste_phase", STE_MAX, "ste_harmonics[i][2]: phase [rad]")),
    "masses": (("double", "masses", MAX_COORDS, None),),
}


def constants_fields() -> list[tuple[str, str, str, int | None]]:
    """Members of the C ``drive_constants`` struct, in order: (dataclass field, C type, member, length).

    ``length`` is None for a scalar.  A field whose annotation has no C
    mapping raises ``TypeError``, so a new kind of field cannot be dropped
    silently from the kernel.
    """
    members = []
    for f in fields(DriveConstants):
        if f.name in TUPLE_FIELDS:
            members += [(f.name, ctype, name, n) for ctype, name, n, _ in TUPLE_FIELDS[f.name]]
        elif f.type in SCALAR_TYPES:
            members.append((f.name, SCALAR_TYPES[f.type], f.name, None))
        else:
            raise TypeError(f"DriveConstants.{f.name}: annotation {f.type!r} has no C type in kernel/interface.py")
    return members


def constants_signature() -> str:
    """One-line description of the struct layout; the compiled kernel reports it so a stale build is refused."""
    return " ".join(f"{ctype} {name}" + (f"[{n}]" if n else "") for _, ctype, name, n in constants_fields())
