"""A sweep file is validated whole before any case runs: every bad name or value names its case and key."""
import pytest

from double_worm_drive.parameters import value_text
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


def _refusal(tmp_path, second_case: str, first_case: str = "gains = {kp = 200.0}\n",
             base: str = '[base]\ndrive = "single-b0"\ncontroller = "pid"\n') -> str:
    """The one-line error of a two-case file whose second case is ``second_case`` (nothing runs)."""
    path = _file(tmp_path, f'[[case]]\n{first_case}[[case]]\n{second_case}\n', base=base)
    with pytest.raises(ValueError) as err:
        load_cases(path, validate=True)
    return str(err.value)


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
    ('params = {"mesh.backlash" = -1e-6}', "params.mesh.backlash",
     f"mesh.backlash = {value_text(-1e-6)} m is out of range"),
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
    text = _refusal(tmp_path, entry)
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


# --- issue 21: what the pre-check let through ---------------------------------------------------------------
@pytest.mark.parametrize("entry,key,match", [
    ("options = {duration = -1}", "options.duration", "-1 is out of range; allowed: (0, 3600]"),
    ("options = {duration = 0}", "options.duration", "0 is out of range"),
    ("options = {duration = 1e308}", "options.duration", "1e+308 is out of range"),
    ("options = {duration = 12345678901234567890}", "options.duration", "integer 12345678901234567890 beyond 2^53"),
    ('params = {"table.inertia" = 1e308}', "params.table.inertia",
     f"table.inertia = {value_text(1e308)} kg.m2 is out of range"),
    ("gains = {kp = 1e308}", "gains.kp", "1e+308 is out of range; allowed: [0, 1e+12]"),
    ("gains = {kp = -100.0}", "gains.kp", "wrong sign"),
    ("gains = {kp = 12345678901234567890}", "gains.kp", "beyond 2^53"),
    ('params = {"table.viscousDamping" = 12345678901234567890}', "params.table.viscousDamping", "beyond 2^53"),
    ('experiment = "reversal"\noptions = {amplitude_deg = 1e308}', "options.amplitude_deg", "out of range"),
    ('experiment = "reversal"\noptions = {amplitude_deg = 170.0}', "options.amplitude_deg", "exceeds the drive's top speed"),
])
def test_values_the_physics_cannot_run_are_refused_before_any_case(tmp_path, entry, key, match):
    text = _refusal(tmp_path, entry)
    assert "\n" not in text
    assert f"case 2 of 2 ([[case]] 2): {key}: " in text and match in text, text


@pytest.mark.parametrize("content,match", [
    (b"", "is empty: it has no [base], [grid] or [[case]] table"),
    (bytes(range(256)) * 2, "is not a UTF-8 text (TOML) file"),
])
def test_an_empty_or_binary_case_file_is_one_line_naming_the_file_and_exit_2(plant_fmu, tmp_path, capsys, content,
                                                                             match):
    path = tmp_path / "cases.toml"
    path.write_bytes(content)
    assert main(["sweep", str(path), "--fmu", str(plant_fmu), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0] and match in err[0], err
    assert not (tmp_path / "o").exists()


def test_a_case_file_that_is_empty_or_binary_names_itself(tmp_path):
    for content, match in ((b"", "is empty"), (b"\xc3\x28 = 1\n\xff\xfe", "is not a UTF-8 text")):
        path = tmp_path / "cases.toml"
        path.write_bytes(content)
        with pytest.raises(ValueError, match=match) as err:
            load_cases(path, validate=True)
        assert str(path) in str(err.value)


def test_a_zip_that_is_not_an_fmu_is_refused_by_the_argument_check(tmp_path, capsys):
    import zipfile

    fake = tmp_path / "fake.fmu"
    with zipfile.ZipFile(fake, "w") as z:
        z.writestr("readme.txt", "not an FMU")
    path = _file(tmp_path, "")
    assert main(["sweep", str(path), "--fmu", str(fake), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is not an FMU: it has no modelDescription.xml" in err[0], err


@pytest.mark.parametrize("entry, key, match", [
    ("gains = {servo_clock = 1e-3}", "gains.servo_clock", "servo_clock"),
    ("gains = {ipo_cycles = 2.5}", "gains.ipo_cycles", "not an integer"),
    ("gains = {lowpass_frequency = 5000.0}", "gains.lowpass_frequency", "below the Nyquist"),
    ("gains = {standstill_window = 1e-6}", "gains.standstill_window", "0.05 arcsec"),
])
def test_industrial_servo_settings_are_checked_before_any_case(tmp_path, entry, key, match):
    """Issue 18, bad input: every servo parameter is refused in a sweep file with its case and key."""
    text = _refusal(tmp_path, entry, first_case="", base='[base]\ndrive = "single-b0"\ncontroller = "industrial"\n')
    assert f"case 2 of 2 ([[case]] 2): {key}: " in text and match in text
