"""Build time: find the C compiler and compile the kernel (and the native setup) into a shared library.

The one place that runs a compiler for the Python package: :func:`build_kernel`
generates the headers (:mod:`.generate`), copies the C sources next to them
and compiles; :func:`compile_library` is the compile-and-report step that
:mod:`..setup_compiled` uses too.  No FMU imports this module: the pythonfmu
FMU ships the library it built (``kernel/``), and :mod:`..compiled` loads it.
Standard library only.
"""
from __future__ import annotations

import os
import shlex
import shutil
import subprocess
import sysconfig
from pathlib import Path

from ..compiled import KERNEL_DIR, KERNEL_SOURCES, library_filename
from . import generate

__all__ = ["KERNEL_CFLAGS", "KernelBuildError", "build_kernel", "compile_library", "compiler"]

#: Flags the kernel is built with.  No contraction into fused multiply-adds and
#: no fast-math: either would change results against the Python model.  No semantic
#: interposition: the exported element functions may be inlined into each other.
KERNEL_CFLAGS = ("-O2", "-fPIC", "-shared", "-std=c99", "-ffp-contract=off", "-fno-fast-math",
                 "-fno-semantic-interposition")


class KernelBuildError(RuntimeError):
    """The C kernel could not be compiled (no compiler, or the compiler failed)."""


def compiler() -> list[str]:
    """Command of the C compiler: the ``CC`` environment variable if set, else Python's configured CC, cc or gcc."""
    if os.environ.get("CC"):
        cmd = shlex.split(os.environ["CC"])
        if not shutil.which(cmd[0]):
            raise KernelBuildError(f"the C compiler CC={os.environ['CC']!r} is not found")
        return cmd
    candidates = []
    cc = sysconfig.get_config_var("CC")
    if cc:
        candidates.append(shlex.split(cc))
    candidates += [["cc"], ["gcc"]]
    for cmd in candidates:
        if cmd and shutil.which(cmd[0]):
            return cmd
    raise KernelBuildError("no C compiler found (tried Python's CC, cc and gcc)")


def build_kernel(out_dir: Path) -> Path:
    """Generate the headers into ``out_dir``, copy the C sources there and compile the kernel.

    Returns the path of the shared library.  Raises :class:`KernelBuildError`
    with the compiler's message when it cannot be built.
    """
    out_dir = Path(out_dir).resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    generate.write_headers(out_dir)
    for name in KERNEL_SOURCES:
        shutil.copyfile(KERNEL_DIR / name, out_dir / name)
    return compile_library(out_dir / library_filename(), [out_dir / "drive_kernel.c"], "the drive kernel")


def compile_library(library: Path, sources, what: str) -> Path:
    """Compile C ``sources`` into the shared ``library`` with :data:`KERNEL_CFLAGS`, in its folder.

    Raises :class:`KernelBuildError` with the compiler's message (``what`` names the build).
    """
    cmd = [*compiler(), *KERNEL_CFLAGS, "-o", str(library), *map(str, sources), "-lm"]
    try:
        run = subprocess.run(cmd, cwd=Path(library).parent, capture_output=True, text=True)
    except OSError as exc:
        raise KernelBuildError(f"cannot run the C compiler {cmd[0]!r}: {exc}") from exc
    if run.returncode != 0:
        raise KernelBuildError(f"compiling {what} failed ({' '.join(cmd)}):\n"
                               f"{run.stderr.strip() or run.stdout.strip()}")
    return library
