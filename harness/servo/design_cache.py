"""An on-disk cache of the industrial servo's design (:func:`harness.servo.industrial_design.design`).

The design scans a few hundred candidate loops with python-control and takes seconds; every process
of the command line needs it for the same few plants.  A result is stored as JSON under
``$XDG_CACHE_HOME/double-worm-drive/`` (default ``~/.cache/double-worm-drive/``), one file per key.

The key is a sha256 of everything the result depends on:

* the design's inputs (the plant's parameter items, the loop, the servo clock, the IPO cycles, the
  torque limit and the margin rules);
* the source of the design and of the model package it linearises (``harness/servo`` design modules
  and every ``.py`` file of ``double_worm_drive``);
* the versions of Python, numpy, scipy and python-control.

A file that cannot be read, parsed or rebuilt into a result, or that names another key, is ignored and
the design is computed afresh.  Files are written to a temporary name and moved into place with
:func:`os.replace`, so parallel workers never see half a file.

``DOUBLE_WORM_DRIVE_DESIGN_CACHE``: ``off`` (or ``0``) disables the cache; any other non-empty value
is the folder to use instead.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import sys
import tempfile
from importlib import metadata
from pathlib import Path

import double_worm_drive
from double_worm_drive.control.feedforward import FeedForward
from double_worm_drive.control.industrial import ServoSettings

from harness.servo.defaults import GM_MIN, PM_MIN

#: Environment variable: ``off``/``0`` disables the cache, another value relocates it.
ENVIRONMENT = "DOUBLE_WORM_DRIVE_DESIGN_CACHE"
#: Bumped when the stored layout changes.
FORMAT = 1
_HERE = Path(__file__).resolve().parent
#: The harness's design modules whose source enters the key (the model package enters whole).
DESIGN_SOURCES = ("industrial_design.py", "design.py", "defaults.py", "design_cache.py")
#: Distributions whose versions enter the key.
DISTRIBUTIONS = ("numpy", "scipy", "control")


def folder() -> Path | None:
    """The cache folder, or None when the cache is disabled."""
    value = os.environ.get(ENVIRONMENT, "")
    if value.lower() in ("off", "0"):
        return None
    if value:
        return Path(value)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "double-worm-drive"


def _source_digest() -> str:
    h = hashlib.sha256()
    package = Path(double_worm_drive.__file__).resolve().parent
    files = [("double_worm_drive/" + p.relative_to(package).as_posix(), p) for p in sorted(package.rglob("*.py"))]
    files += [("harness/servo/" + name, _HERE / name) for name in DESIGN_SOURCES]
    for name, path in files:
        h.update(name.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


def _versions() -> dict:
    out = {"python": sys.version}
    for name in DISTRIBUTIONS:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def key(params: dict, loop: str, **options) -> str:
    """The sha256 (hex) naming the design of ``params`` and ``loop`` with ``design``'s keyword ``options``."""
    inputs = {"format": FORMAT, "plant": sorted([str(k), repr(v)] for k, v in params.items()), "loop": loop,
              "options": sorted([str(k), repr(v)] for k, v in options.items()),
              "sources": _source_digest(), "versions": _versions()}
    return hashlib.sha256(json.dumps(inputs, sort_keys=True).encode()).hexdigest()


# --- JSON form of a design result --------------------------------------------------------------------
def _float(value):
    """A float as JSON keeps it exactly (repr digits), with the non-finite ones spelled out."""
    if math.isnan(value):
        return "nan"
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    return value


def _unfloat(value):
    if isinstance(value, str):
        return {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}[value]
    return float(value)


def _encode(value):
    if isinstance(value, ServoSettings):
        return {"__servo_settings__": {f.name: _encode(getattr(value, f.name)) for f in dataclasses.fields(value)}}
    if isinstance(value, FeedForward):
        return {"__feedforward__": {f.name: _encode(getattr(value, f.name)) for f in dataclasses.fields(value)}}
    if isinstance(value, dict):
        return {"__dict__": [[k, _encode(v)] for k, v in value.items()]}
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, int):
        return {"__int__": int(value)}
    if isinstance(value, float):
        return {"__float__": _float(float(value))}
    raise TypeError(f"a design result holds a {type(value).__name__}, which the cache does not store")


def _decode(value):
    if isinstance(value, dict):
        (tag, inner), = value.items()
        if tag == "__servo_settings__":
            fields = {k: _decode(v) for k, v in inner.items()}
            return ServoSettings(**fields)
        if tag == "__feedforward__":
            return FeedForward(**{k: _decode(v) for k, v in inner.items()})
        if tag == "__dict__":
            return {k: _decode(v) for k, v in inner}
        if tag == "__int__":
            return int(inner)
        if tag == "__float__":
            return _unfloat(inner)
        raise ValueError(f"unknown tag {tag!r}")
    if value is None or isinstance(value, (bool, str)):
        return value
    raise ValueError(f"unexpected {type(value).__name__} in a stored design")


def encode(result: dict) -> dict:
    """The JSON form of a design result (exact: floats by their repr digits, types kept)."""
    return _encode(result)


def decode(stored) -> dict:
    """A design result from :func:`encode`'s form (ValueError/TypeError/KeyError if it is not one)."""
    out = _decode(stored)
    if not isinstance(out, dict) or not isinstance(out.get("settings"), ServoSettings):
        raise ValueError("not a design result")
    return out


# --- the cache ---------------------------------------------------------------------------------------
def path_for(name: str) -> Path | None:
    """The file of key ``name`` in the cache folder (None: cache disabled)."""
    where = folder()
    return None if where is None else where / f"industrial-{name}.json"


def load(name: str) -> dict | None:
    """The stored result of key ``name``, or None (disabled, absent, unreadable, corrupt or another key's)."""
    path = path_for(name)
    if path is None:
        return None
    try:
        stored = json.loads(path.read_text(encoding="utf-8"))
        if stored.get("key") != name:
            return None
        return decode(stored["result"])
    except (OSError, ValueError, TypeError, KeyError, AttributeError):
        return None


def store(name: str, result: dict) -> Path | None:
    """Write ``result`` under key ``name`` atomically; None if disabled or the folder is not writable."""
    path = path_for(name)
    if path is None:
        return None
    text = json.dumps({"key": name, "result": encode(result)}, allow_nan=False)
    partial = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile("w", encoding="utf-8", dir=path.parent, prefix=path.stem + ".",
                                         suffix=".tmp", delete=False) as f:
            partial = f.name
            f.write(text)
        os.replace(partial, path)  # atomic: a parallel reader sees the old file, none, or the whole new one
    except OSError:
        if partial is not None:
            try:
                os.unlink(partial)
            except OSError:
                pass
        return None  # a read-only or full cache only costs the time of the next design
    return path


def cached_design(params: dict, loop: str, announce=None, **options) -> dict:
    """:func:`harness.servo.industrial_design.design` (``params``, ``loop``, keyword ``options``), from
    the cache when it holds this key, else computed and stored; ``announce()``, if given, runs just
    before a design is computed (not on a hit)."""
    name = key(params, loop, **options)
    result = load(name)
    if result is None:
        from harness.servo.industrial_design import design  # python-control: seconds to import

        if announce is not None:
            announce()
        result = design(params, loop, **options)
        store(name, result)
    return result


def summary(result: dict) -> dict:
    """The JSON report of a design (:func:`harness.servo.industrial_design.design`): margins of each
    loop in both friction states, crossovers, the chosen filters and the symmetrisation (units by key suffix)."""
    s = result["settings"]
    return {"speed_loop": result["speed_margins"], "speed_crossover_rad_s": result["speed_bandwidth_rad_s"],
            "position_loop": result["position_margins"], "relative_loop": result["relative_margins"],
            "kv": s.kv, "lowpass_frequency": s.lowpass_frequency, "notch1_frequency": s.notch1_frequency,
            "notch2_frequency": s.notch2_frequency, "symmetrisation_time_s": result["symmetrisation_time_s"],
            "designs_evaluated": result["designs_evaluated"], "pm_min_deg": PM_MIN, "gm_min_dB": GM_MIN}
