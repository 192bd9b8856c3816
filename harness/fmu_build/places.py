"""Where each FMU goes, and what kind an FMU file is: one place per FMU.

The pythonfmu FMUs and their SSP go in ``dist/``, the native ones in
``dist/native/`` (``python -m harness build`` writes both); neither build
overwrites an FMU of the other kind.  Standard library only.
"""
from __future__ import annotations

import zipfile
from pathlib import Path

__all__ = ["DEFAULT_NATIVE_OUT", "DEFAULT_OUT", "fmu_kind", "refuse_other_kind"]

#: Where the pythonfmu FMUs and their SSP go, relative to the working directory.
DEFAULT_OUT = Path("dist")
#: Where the native FMUs and their SSP go.
DEFAULT_NATIVE_OUT = DEFAULT_OUT / "native"


def fmu_kind(path: Path) -> str | None:
    """``"native"`` or ``"pythonfmu"`` for an existing FMU file, None if there is none (or it is no FMU)."""
    try:
        with zipfile.ZipFile(path) as z:
            names = set(z.namelist())
    except (OSError, zipfile.BadZipFile):
        return None
    if "resources/slavemodule.txt" in names:
        return "pythonfmu"
    if any(n.startswith("sources/") for n in names) and "modelDescription.xml" in names:
        return "native"
    return None


def refuse_other_kind(target: Path, kind: str) -> None:
    """Raise ``FileExistsError`` if ``target`` is an FMU of the other kind than ``kind`` (one place per FMU)."""
    found = fmu_kind(Path(target))
    if found is not None and found != kind:
        raise FileExistsError(f"{target} is a {found} FMU; not overwriting it with the {kind} build (the native "
                              f"FMUs go in {DEFAULT_NATIVE_OUT}/, the pythonfmu FMUs in dist/)")
