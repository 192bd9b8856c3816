"""A sweep file is validated whole before any case runs: every bad name or value names its case and key."""
import pytest

from harness.campaigns.cases import Case, check_cases, load_cases
from harness.cli import main

BASE = '''
[base]
drive = "single-b0"
loop = "semi"
controller = "pid"
experiment = "step"
[base.options]
duration = 0.15
'''


def _file(tmp_path, text, base=BASE):
    path = tmp_path / "cases.toml"
    path.write_text(base + text)
    return path


def test_a_sweep_file_whose_third_case_is_bad_runs_no_case_and_writes_nothing(plant_fmu, tmp_path, capsys):
    cases = _file(tmp_path, '[[case]]\n[[case]]\ngains = {kp = 300.0}\n[[case]]\ndrive = "no-such-drive"\n'
                            '[[case]]\ngains = {kp = 500.0}\n')
    out = tmp_path / "out"
    assert main(["sweep", str(cases), "--fmu", str(plant_fmu), "--out", str(out)]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert len(err) == 1, err
    assert "case 3 of 4 ([[case]] 3): drive: unknown drive 'no-such-drive'" in err[0]
    assert "nothing was run" in err[0]
    assert not out.exists()  # no folder, no sweep.jsonl, no rows
    assert captured.out == ""


@pytest.mark.parametrize("entry,key,match", [
    ('experiment = "dance"', "experiment", "unknown experiment 'dance'"),
    ('loop = "open"', "loop", "unknown loop 'open'"),
    ('controller = "fuzzy"', "controller", "unknown controller 'fuzzy'"),
    ('law = "magic"', "law", "unknown torque law 'magic'"),
    ('step = 0.0', "step", "expected a positive number"),
    ('params = {"mesh.colour" = 1.0}', "params.mesh.colour", "unknown FMU parameter 'mesh.colour'"),
    ('params = {"mesh.backlash" = -1e-6}', "params.mesh.backlash", "mesh.backlash = -1e-06 is out of range"),
    ('params = {"table.coulombTorque" = 9.0, "table.staticTorque" = 1.0}', "params", "below table.coulombTorque"),
    ('options = {flavour = 1}', "options.flavour", "unknown option 'flavour' for experiment 'step'"),
    ('options = {duration = "long"}', "options.duration", "expected a finite number"),
    ('experiment = "reversal"\noptions = {kind = "square"}', "options.kind", "expected 'sine' or 'triangle'"),
    ('gains = {kq = 1.0}', "gains.kq", "unknown gain 'kq' for the pid controller"),
    ('controller = "cascade"\ngains = {kp = 1.0}', "gains.kp", "unknown gain 'kp' for the cascade controller"),
    ('controller = "industrial"\ngains = {kp = 1.0}', "gains.kp", "unknown gain 'kp' for the industrial controller"),
    ('gains = {kp = "high"}', "gains.kp", "expected a finite number"),
    ('gains = {kp = 200.0}', "case", "duplicate of case 1"),
])
def test_each_bad_key_is_named_with_its_case(tmp_path, entry, key, match):
    path = _file(tmp_path, f'[[case]]\ngains = {{kp = 200.0}}\n[[case]]\n{entry}\n', base='[base]\ndrive = "single-b0"\ncontroller = "pid"\n')
    with pytest.raises(ValueError) as err:
        load_cases(path, validate=True)
    text = str(err.value)
    assert "\n" not in text
    assert f"case 2 of 2 ([[case]] 2): {key}: " in text and match in text


def test_a_bad_grid_value_names_its_grid_point_and_all_problems_are_counted(tmp_path):
    path = _file(tmp_path, '[grid]\ndrive = ["single-b0", "warp"]\n"gains.kp" = [100.0, 200.0]\n')
    with pytest.raises(ValueError) as err:
        load_cases(path, validate=True)
    text = str(err.value)
    assert "case 3 of 4 ([base], grid drive='warp', gains.kp=100.0): drive: unknown drive 'warp'" in text
    assert "2 invalid case(s)" in text
    assert len(load_cases(path)) == 4  # without validate the file still loads (run_sweep makes error rows)


def test_valid_cases_pass_and_python_cases_can_be_checked_too():
    good = [Case(drive="single-b0", experiment="rest", options={"settle": 0.2}),
            Case(drive="double", loop="full", gains={"kv": 60.0}, params={"mesh.backlash": 5e-6}),
            Case(drive="double", experiment="lost-motion", options={"positions_deg": [0.0, 90.0]})]
    check_cases(good)
    with pytest.raises(ValueError, match=r"cases: case 2 of 2: options.positions_deg: expected a non-empty list"):
        check_cases([good[0], Case(experiment="lost-motion", options={"positions_deg": []})])
