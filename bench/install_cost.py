"""What the prerequisites cost to install: the Debian packages' sizes and the Python packages' installed size.

Not a test.  Two parts, each printed as one line per item:

1. for each Debian package named on the command line (default: ``gcc``, the
   win64 cross-compiler ``gcc-mingw-w64-x86-64`` and ``wine64``), the
   packages of its dependency closure (``apt-cache depends --recurse``,
   without recommends or suggests) that are not in Debian's required or
   important set, with their download and installed sizes from
   ``apt-cache show``.  Every alternative of an ``a | b`` dependency is
   counted, so the figures are an upper bound; packages already installed
   are counted too, so they are the cost on a minimal system;
2. the installed size of this project's Python dependencies in the running
   interpreter's environment (``pip install .``), and what the ``test``
   extra adds (``pip install ".[test]"``), summed over each distribution's
   recorded files.

Usage: python bench/install_cost.py [DEBIAN_PACKAGE ...]
"""
from __future__ import annotations

import importlib.metadata as metadata
import os
import shutil
import subprocess
import sys

DEFAULT_PACKAGES = ("gcc", "gcc-mingw-w64-x86-64", "wine64")


def _apt(*args: str) -> str:
    return subprocess.run(["apt-cache", *args], capture_output=True, text=True).stdout


def apt_closure(package: str) -> set[str]:
    """Names in the recursive dependency closure of ``package`` (recommends and suggests left out)."""
    out = _apt("depends", "--recurse", "--no-recommends", "--no-suggests", "--no-conflicts", "--no-breaks",
               "--no-replaces", "--no-enhances", package)
    return {line.strip() for line in out.splitlines() if line and not line.startswith((" ", "<"))}


def apt_fields(name: str) -> dict:
    fields = {}
    for line in _apt("show", "--no-all-versions", name).splitlines():
        key, sep, value = line.partition(":")
        if sep and not line.startswith(" "):
            fields.setdefault(key, value.strip())
    return fields


def apt_cost(package: str) -> tuple[int, float, float]:
    """(packages, download MB, installed MB) beyond Debian's required/important set."""
    count, download, installed = 0, 0, 0
    for name in apt_closure(package):
        f = apt_fields(name)
        if not f or f.get("Priority") in ("required", "important") or f.get("Essential") == "yes":
            continue
        count += 1
        download += int(f.get("Size", 0))
        installed += int(f.get("Installed-Size", 0))  # KiB
    return count, download / 1e6, installed / 1e3


def _size(dist) -> int:
    total = 0
    for f in dist.files or []:
        try:
            total += os.path.getsize(dist.locate_file(f))
        except OSError:
            pass
    return total


def python_closure(extras: tuple[str, ...] = ()) -> dict:
    """Installed distributions that ``double-worm-drive`` (with ``extras``) pulls in, by normalised name."""
    from packaging.requirements import Requirement

    seen, todo = {}, [(Requirement("double-worm-drive"), extras)]
    while todo:
        req, active = todo.pop()
        key = req.name.lower().replace("_", "-")
        if key in seen:
            continue
        try:
            dist = metadata.distribution(req.name)
        except metadata.PackageNotFoundError:
            continue
        seen[key] = dist
        for text in dist.requires or []:
            sub = Requirement(text)
            if sub.marker and not any(sub.marker.evaluate({"extra": e}) for e in (active or ("",))):
                continue
            todo.append((sub, tuple(sub.extras)))
    return seen


def main(argv=None) -> int:
    packages = (argv if argv is not None else sys.argv[1:]) or list(DEFAULT_PACKAGES)
    if shutil.which("apt-cache"):
        for package in packages:
            count, download, installed = apt_cost(package)
            print(f"apt {package}: {count} packages, download {download:.0f} MB, installed {installed:.0f} MB")
    else:
        print("apt-cache not found: Debian package sizes skipped")
    base, test = python_closure(), python_closure(("test",))
    size_base = sum(_size(d) for d in base.values()) / 1e6
    size_test = sum(_size(d) for d in test.values()) / 1e6
    print(f"pip install .: {len(base)} distributions, {size_base:.0f} MB installed")
    print(f'pip install ".[test]": {len(test) - len(base)} more distributions, {size_test - size_base:.0f} MB more')
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
