"""The C text the FMU build writes: the one escaper of C strings and comments, numbers and macro names.

Every generated header uses these: the kernel's and the setup's
(``harness/fmu_build/kernel_headers.py``, ``setup_headers.py``) and the native FMUs' variable
tables (:mod:`harness.cosim.native_build`, :mod:`harness.cosim.native_plant`).  Standard library
only; build time, never shipped in an FMU.
"""
from __future__ import annotations

import re
import sys
from pathlib import Path
from typing import Callable

__all__ = ["c_comment", "c_double", "c_string", "headers_main", "macro_name", "unique_macros"]


def c_comment(text: str) -> str:
    """``text`` inside a C block comment: a ``*/`` in it cannot end the comment."""
    return text.replace("*/", "* /")


def c_string(text: str | None) -> str:
    """A C string literal of ``text`` (``NULL`` for None): quotes and backslashes escaped, non-ASCII as UTF-8 octal."""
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


def c_double(value: float) -> str:
    """A C literal of exactly the same double (repr is the shortest round-tripping decimal)."""
    text = repr(float(value))
    if text in ("inf", "-inf", "nan"):
        raise ValueError(f"non-finite value {value!r} cannot be a C constant here")
    return text


def macro_name(name: str) -> str:
    """C macro fragment of an FMI name: ``wormA.frictionForce`` -> ``WORM_A_FRICTION_FORCE``."""
    s = re.sub(r"(?<=[a-z0-9])(?=[A-Z])", "_", name)
    return re.sub(r"[^A-Za-z0-9]+", "_", s).upper()


def unique_macros(prefix: str, names) -> list[str]:
    """``prefix`` + :func:`macro_name` of each name; ``ValueError`` if two names give one macro."""
    macros = [prefix + macro_name(n) for n in names]
    if len(set(macros)) != len(macros):
        raise ValueError(f"two names map to the same C macro under {prefix}")
    return macros


def headers_main(argv: list[str] | None, module: str, write: Callable[[Path], list[Path]]) -> int:
    """A generator's command line, ``python -m MODULE OUT_DIR``: write its headers there and print their paths."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print(f"usage: python -m {module} OUT_DIR", file=sys.stderr)
        return 2
    for path in write(Path(args[0])):
        print(path)
    return 0
