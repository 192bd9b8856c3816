"""The experiment registry against the modules that read it: the CLI, the commands, the sweep cases, the matrix,
the cost, the units of the JSON keys and the documentation's tables."""
import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from harness import commands
from harness.campaigns import cases, runner
from harness.campaigns.cost import cost_weights
from harness.cli import build_parser
from harness.experiments.matrix import FIGURES
from harness.experiments.registry import (BY_NAME, CASE_EXPERIMENTS, COMMANDS, COST_TERMS, EXPERIMENTS, MATRIX,
                                          experiment)
from harness.units import key_unit, unit_of

ROOT = Path(__file__).resolve().parents[3]
#: The options every closed-loop subcommand takes besides its own, and those every subcommand with an FMU takes.
DRIVE_OPTIONS = ["--drive", "--loop", "--controller", "--torque-limit", "--tension"]
FRAME_OPTIONS = ["-h", "--fmu", "--out"]


def _subparsers():
    return build_parser("python -m harness")._subparsers._group_actions[0].choices


def test_names_are_unique_and_every_function_an_entry_names_exists():
    assert len(BY_NAME) == len(EXPERIMENTS)
    for entry in EXPERIMENTS:
        for which in ("run", "case_run", "cell_run"):
            if getattr(entry, which) is not None:
                assert callable(entry.function(which)), (entry.name, which)
        if entry.command:
            assert callable(getattr(commands, entry.command)), entry.command
    with pytest.raises(ValueError, match="unknown experiment 'nope'; choose from lost-motion"):
        experiment("nope")


def test_each_experiment_subcommand_has_exactly_the_entry_options():
    subparsers = _subparsers()
    for entry in COMMANDS:
        flags = [a.option_strings[0] for a in subparsers[entry.name]._actions]
        assert flags == FRAME_OPTIONS + (DRIVE_OPTIONS if entry.closed_loop else []) + [o.flag for o in entry.options]
        actions = {a.option_strings[0]: a for a in subparsers[entry.name]._actions}
        for option in entry.options:
            action = actions[option.flag]
            assert (action.default, action.help) == (option.default, option.help)
            assert (tuple(action.choices) if action.choices else None) == option.choices


@pytest.mark.parametrize("entry", [e for e in COMMANDS if any(o.kind == "count" for o in e.options)],
                         ids=lambda e: e.name)
def test_a_count_below_its_minimum_is_refused_by_the_parser(entry, capsys):
    parser = build_parser("python -m harness")
    for option in (o for o in entry.options if o.kind == "count"):
        with pytest.raises(SystemExit):
            parser.parse_args([entry.name, option.flag, str(option.minimum - 1)])
        assert f"expected an integer >= {option.minimum}" in capsys.readouterr().err


def test_the_sweep_cases_read_the_registry():
    assert cases.EXPERIMENTS == tuple(e.name for e in CASE_EXPERIMENTS)
    for entry in CASE_EXPERIMENTS:
        assert cases.DEFAULT_OPTIONS[entry.name] == {o.name: o.default for o in entry.case_options}
        assert callable(entry.function("case_run"))


def test_an_option_name_has_one_range_and_one_type_in_every_experiment():
    seen = {}
    for entry in CASE_EXPERIMENTS:
        for option in entry.case_options:
            shape = (option.bounds, option.low_included, option.choices, type(option.default))
            assert seen.setdefault(option.name, shape) == shape, option.name
            if option.bounds is not None:
                assert option.low <= option.default <= option.high if not isinstance(option.default, list) else \
                    all(option.low <= v <= option.high for v in option.default)


def test_each_case_option_default_is_a_valid_case():
    for entry in CASE_EXPERIMENTS:
        case = cases.Case(drive="double", loop="semi", experiment=entry.name, options=entry.default_case_options())
        assert cases.case_problems(case) == [], entry.name


class _AnyFigure(dict):
    """A stand-in result that has every key (1.0), so a case function's output shows which keys it writes."""

    def __missing__(self, key):
        return 1.0


@pytest.mark.parametrize("entry", CASE_EXPERIMENTS, ids=lambda e: e.name)
def test_a_case_run_writes_exactly_the_metrics_the_entry_lists(entry, monkeypatch):
    from harness.experiments import positioning, tracking
    from harness.servo import loop

    def fake(*args, **kwargs):
        return _AnyFigure(), None

    for module, name in ((positioning, "lost_motion"), (positioning, "iso230_test"), (tracking, "reversal"),
                         (tracking, "hold_at_rest")):
        monkeypatch.setattr(module, name, fake)
    def held_at_the_target(master, config, reference, stop):
        """A step response that is at its target from t = 0 (the real step metrics are computed from it)."""
        time = np.linspace(0.0, stop, 101)
        return {"time": time, "table.angle": np.full_like(time, reference(0.0)[0])}

    monkeypatch.setattr(loop, "run_loop", held_at_the_target)
    metrics = entry.function("case_run")(None, SimpleNamespace(step=1e-3), entry.default_case_options())
    metrics.pop(runner._STATUS, None)
    assert tuple(metrics) == entry.metrics


def test_every_json_key_an_entry_lists_has_a_unit():
    keys = {k for e in EXPERIMENTS for k in (*e.metrics, *e.figures, *(c.key for c in e.columns))}
    missing = sorted(k for k in keys if key_unit(k) is None and k != "limit_cycle")  # limit_cycle: a boolean
    assert keys and not missing, missing


def test_the_matrix_reads_its_experiments_figures_and_columns():
    assert FIGURES == {e.matrix: e.figures for e in MATRIX}
    for entry in MATRIX:
        assert {c.key for c in entry.columns} <= set(entry.figures), entry.name
        assert set(dict(entry.result_keys)) <= set(entry.figures), entry.name
        assert callable(entry.function("cell_run"))


def test_the_cost_weighs_metrics_that_the_tuning_case_writes():
    assert cost_weights() == {t.name: t.weight for t in COST_TERMS}
    assert all(unit_of(f"cost_weights.{t.name}") for t in COST_TERMS)  # tune.json's cost_weights have units
    tuning = BY_NAME["tuning"]
    for entry in EXPERIMENTS:
        for term in entry.cost:
            assert term.metric in entry.metrics + entry.figures and term.metric in tuning.metrics, term


# --------------------------------------------------------------------------- the documentation's tables
def _table(text: str, head: str) -> list[list[str]]:
    """The rows of the Markdown table whose header line starts with ``head``, as cells."""
    lines = text.split("\n" + head, 1)[1].split("\n\n", 1)[0].splitlines()[2:]
    return [[c.strip() for c in line.strip("|").split("|")] for line in lines]


def _number(text: str):
    value = float(text)
    return int(value) if value.is_integer() and "." not in text else value


def test_the_case_experiments_table_of_docs_tuning_md_is_the_registry():
    text = (ROOT / "docs" / "tuning.md").read_text(encoding="utf-8")
    rows = _table(text, "| experiment | options (defaults) | metrics |")
    assert [row[0].strip("`") for row in rows] == list(cases.EXPERIMENTS)
    for name, options, metrics in rows:
        entry = BY_NAME[name.strip("`")]
        keys = re.findall(r"`([^`]+)`", metrics)
        expanded = [k for key in keys for k in ([f"iso_{s}_arcsec" for s in key[4:-7].split("/")]
                                                 if "/" in key else [key])]
        assert sorted(expanded) == sorted(entry.metrics), name
        found = re.findall(r"`(\w+)` (\[[^]]*\]|\S+?)(?:,|$)", options)
        documented = {k: ([_number(v) for v in value.strip("[]").split(",")] if value.startswith("[") else
                          value if value.isalpha() else _number(value)) for k, value in found}
        assert documented == entry.default_case_options(), name
    field = _table(text, "| field | meaning |")
    assert dict((r[0], r[1]) for r in field)["`experiment`"] == ", ".join(f"`{n}`" for n in cases.EXPERIMENTS)


def test_the_readme_lists_every_experiment_subcommand():
    readme = ROOT / "README.md"
    if not readme.is_file():
        pytest.skip("no README.md beside the tests (installed without the sources)")
    rows = _table(readme.read_text(encoding="utf-8"), "| subcommand | what it measures |")
    assert {e.name for e in COMMANDS} <= {row[0].strip("`") for row in rows}
    assert {row[0].strip("`") for row in rows} <= set(_subparsers())
