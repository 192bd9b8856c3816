"""``python -m harness sweep`` and ``tune``: files written, failed rows reported, bad input is exit code 2.

(A case file with an invalid case runs nothing: tests/harness/campaigns/test_sweep_file.py.)
"""
import json

import pandas as pd
import pytest

from harness.cli import main

TOML = '''
[base]
drive = "single-b0"
loop = "semi"
controller = "pid"
experiment = "step"
[base.options]
duration = 0.15
[grid]
"gains.kp" = [200.0, 400.0]
[[case]]
[[case]]
params = {"worm.meshStiffness" = 1e11}
'''


def test_sweep_cli_writes_the_table_and_exits_1_when_a_case_failed(plant_fmu, tmp_path, capsys):
    cases = tmp_path / "cases.toml"
    cases.write_text(TOML)
    out = tmp_path / "out"
    assert main(["sweep", str(cases), "--fmu", str(plant_fmu), "--out", str(out)]) == 1
    table = pd.read_csv(out / "sweep.csv")
    assert len(table) == 4 and (table["status"] == "ok").sum() == 2
    text = capsys.readouterr().out
    assert "2 ok, 2 failed" in text and "stability limit" in text  # valid cases that fail as they run: rows
    # --resume keeps the two finished cases and retries only the two failed ones
    before = (out / "sweep.jsonl").read_text().splitlines()
    assert main(["sweep", str(cases), "--fmu", str(plant_fmu), "--out", str(out), "--resume"]) == 1
    after = (out / "sweep.jsonl").read_text().splitlines()
    assert after[:4] == before and len(after) == 6
    assert all(json.loads(line)["status"] != "ok" for line in after[4:])


@pytest.mark.parametrize("argv,match", [
    (["sweep", "missing.toml"], "cannot read case file"),
    (["sweep", "CASES", "--jobs", "0"], "--jobs: expected an integer >= 1"),
    (["tune", "--scales", "0,1"], "--scales: expected a positive number"),
    (["tune", "--iso-runs", "1"], "--iso-runs: expected an integer >= 2"),
    (["tune", "--param", "novalue"], "NAME=VALUE"),
])
def test_bad_sweep_and_tune_input_is_a_one_line_error(plant_fmu, tmp_path, capsys, argv, match):
    cases = tmp_path / "cases.toml"
    cases.write_text(TOML)
    argv = [str(cases) if a == "CASES" else (str(tmp_path / a) if a == "missing.toml" else a) for a in argv]
    assert main(argv + ["--fmu", str(plant_fmu), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and match in err[0]


@pytest.mark.slow
def test_tune_cli_reports_the_design_the_runs_and_the_best_gains(plant_fmu, tmp_path, capsys):
    out = tmp_path / "tune"
    assert main(["tune", "--fmu", str(plant_fmu), "--out", str(out), "--drives", "single-b0", "--loop", "semi",
                 "--scales", "1", "--ki-scales", "1", "--iso-targets", "1"]) == 0
    summary = json.loads((out / "tune.json").read_text())
    entry = summary["drives"]["single-b0"]
    assert entry["runs"] == 1 and entry["design"]["linear"]["pm_deg"] >= 45
    assert entry["best"]["case"] == entry["at_design"]["case"]  # one candidate: the design itself
    assert entry["best"]["m.cost"] > 0
    assert summary["cost_weights"] == {"A": 1.0, "spike": 0.5, "settling_s": 100.0}
    assert "| single-b0 |" in (out / "tune.md").read_text()
