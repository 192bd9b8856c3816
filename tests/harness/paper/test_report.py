"""``python -m harness paper``: the reduced job writes every figure and table docs/paper-reproduction.md shows."""
import json
import re
from pathlib import Path

import pytest

from harness.cli import main

DOC = Path(__file__).resolve().parents[3] / "docs" / "paper-reproduction.md"


@pytest.fixture(scope="module")
def reduced(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    assert main(["paper", "--reduced", "--out", str(out)]) == 0
    return out


def test_reduced_job_writes_every_figure_the_doc_shows(reduced):
    summary = json.loads((reduced / "paper.json").read_text())
    produced = set(summary["figures"].values())
    for name in produced:
        assert (reduced / name).stat().st_size > 10_000
    shown = set(re.findall(r"\]\(paper/([\w.]+\.png)\)", DOC.read_text()))
    assert shown, "the doc shows no figures"
    assert shown <= produced, shown - produced


def test_reduced_job_writes_the_doc_tables(reduced):
    md = (reduced / "paper.md").read_text()
    for heading in ("## Table 1", "## Table 3", "## Table 4", "## Dimensional model"):
        assert heading in md
    for heading in re.findall(r"^## (Table \d)", DOC.read_text(), flags=re.M):
        assert f"## {heading}" in md
    summary = json.loads((reduced / "paper.json").read_text())
    assert all(r["match"] for r in summary["table1"])
    assert {r["verdict"] for r in summary["table3"] + summary["table4"]} <= {
        "reproduces", "qualitative only", "does not reproduce"}


def test_unwritable_output_is_a_one_line_error(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["paper", "--reduced", "--out", str(blocker / "sub")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot write" in err[0]


def test_paper_json_is_strict_and_declares_its_units(reduced):
    """Strict JSON (no NaN literal) with units: dimensionless by default, SI for the dimensional runs."""
    text = (reduced / "paper.json").read_text()
    summary = json.loads(text, parse_constant=lambda name: pytest.fail(f"non-strict JSON constant {name}"))
    units = summary["units"]
    assert units["default"] == "1" and units["runtime_s"] == "s"
    for case in ("conventional", "preloaded"):
        assert units[f"dimensional.{case}.torque"] == "N.m" and f"{case}" in summary["dimensional"]
