"""The CLI and the sweep cases as users see them, held fixed across refactors.

``public_interfaces.json`` beside this file was written by :func:`snapshot`
run on the code of release 0.2's tree before the experiment registry
(``python tests/harness/test_public_interfaces.py --write FILE`` in that
checkout): every subcommand's ``--help``, every option's name, default,
choices and help, each string default as its type converts it, the sweep
cases' experiments and option defaults, choices and ranges, the tuning
cost's weights and report table, and the comparison matrix's columns.  The test computes the
same from the code under test; any difference is a change of a public
interface.
"""
from __future__ import annotations

import json
import math
import os
import sys
from pathlib import Path

SNAPSHOT = Path(__file__).with_name("public_interfaces.json")
#: The terminal width the help is formatted for (argparse reads ``COLUMNS``).
COLUMNS = "100"
PROG = "python -m harness"


def _plain(value):
    """A JSON value for a default: lists and tuples as lists, paths as text, floats rounded to 12 digits."""
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, float):
        return float(f"{value:.12g}") if math.isfinite(value) else str(value)
    if value is None or isinstance(value, (bool, int, str)):
        return value
    return str(value)


def _actions(parser) -> list[dict]:
    """Each argument of ``parser``: names, default, choices, help, count, and a string default converted."""
    found = []
    for action in parser._actions:
        if action.help == "==SUPPRESS==" or type(action).__name__ == "_SubParsersAction":
            continue
        entry = {"option_strings": action.option_strings, "dest": action.dest, "default": _plain(action.default),
                 "choices": _plain(list(action.choices)) if action.choices else None, "help": action.help,
                 "nargs": action.nargs, "const": _plain(action.const), "required": action.required,
                 "action": type(action).__name__, "type": getattr(action.type, "__name__", None)}
        if isinstance(action.default, str) and action.type is not None and action.dest not in ("fmu", "out"):
            entry["converted_default"] = _plain(action.type(action.default))
        found.append(entry)
    return found


def _matrix_tables() -> dict:
    """The comparison matrix printed from two made-up rows (every figure present; one without ISO 230-2)."""
    from harness.experiments.matrix import FIGURES, format_matrix

    keys = [k for keys in FIGURES.values() for k in keys]
    full = {"drive": "double", "loop": "semi", "controller": "industrial", "status": "ok",
            **{k: 0.125 * (i + 1) for i, k in enumerate(keys)}}
    short = {k: v for k, v in full.items() if not k.startswith("iso_")}
    return {"figures": {name: list(keys) for name, keys in FIGURES.items()},
            "text": format_matrix([full]), "markdown": format_matrix([full], markdown=True),
            "short": format_matrix([short])}


def _tuning_table() -> list[str]:
    """The tuning report's Markdown table from a made-up refinement result of each controller kind."""
    from harness.campaigns.tables import tuning_header, tuning_rows

    lines = tuning_header()
    for controller, kp, ki in (("pid", "kp", "ki"), ("cascade", "kv", "ki_v")):
        best = {"case": "b", f"gain.{kp}": 12.5, f"gain.{ki}": 0.75, "m.cost": 3.25, "m.iso_A_arcsec": 1.125,
                "m.reversal_spike_arcsec": 2.5, "m.settling_time_s": 0.0125, "lin.pm_deg": 50.0, "lin.gm_dB": 7.5,
                "lin.bandwidth_rad_s": 300.0}
        design = {"controller": controller, "gains": {kp: 10.0, ki: 0.5},
                  "linear": {"pm_deg": 55.0, "gm_dB": 8.0, "bandwidth_rad_s": 250.0}}
        lines += tuning_rows(controller, {"design": design, "best": best, "runs": 9,
                                          "at_design": {**best, "status": "ok", "m.cost": 4.5},
                                          "best_ignoring_margins": {**best, "case": "free", "m.cost": 2.0},
                                          "rejected_by_margins": 2})
    return lines


def snapshot() -> dict:
    """The public interfaces of the importable ``harness`` (see the module docstring)."""
    from harness.campaigns import cases
    from harness.campaigns.cost import cost_weights
    from harness.cli import build_parser

    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = COLUMNS
    try:
        parser = build_parser(PROG)
        subparsers = parser._subparsers._group_actions[0].choices
        helps = {"": parser.format_help(), **{name: p.format_help() for name, p in subparsers.items()}}
    finally:
        if old is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = old
    return {
        "subcommands": list(subparsers),
        "help": helps,
        "actions": {"": _actions(parser), **{name: _actions(p) for name, p in subparsers.items()}},
        "cases": {"experiments": sorted(cases.EXPERIMENTS),
                  "default_options": {name: [[k, _plain(v)] for k, v in options.items()]
                                      for name, options in cases.DEFAULT_OPTIONS.items()},
                  "option_choices": {k: list(v) for k, v in cases.OPTION_CHOICES.items()},
                  "option_ranges": {k: list(v) for k, v in cases.OPTION_RANGES.items()}},
        "cost_weights": cost_weights(),
        "matrix": _matrix_tables(),
        "tuning_table": _tuning_table(),
    }


def test_public_interfaces_are_unchanged():
    expected = json.loads(SNAPSHOT.read_text(encoding="utf-8"))
    found = json.loads(json.dumps(snapshot()))
    for part in expected:
        if part == "help":
            for name, text in expected["help"].items():
                assert found["help"].get(name) == text, f"--help of {name or 'the program'}"
        assert found[part] == expected[part], part
    assert set(found) == set(expected)


if __name__ == "__main__":  # python tests/harness/test_public_interfaces.py --write FILE
    if sys.argv[1:2] != ["--write"] or len(sys.argv) != 3:
        sys.exit("usage: test_public_interfaces.py --write FILE")
    Path(sys.argv[2]).write_text(json.dumps(snapshot(), indent=1, sort_keys=False) + "\n", encoding="utf-8")
