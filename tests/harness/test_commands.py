"""The commands' JSON: strict, and a unit for every numeric field (``units``, by dotted path).

Each command runs once with small options.  A new numeric field without a
unit suffix or an entry in harness/units.py makes this test fail.
"""
import json

import pytest

from harness.cli import main
from harness.units import KEY_UNITS, numeric_fields, unit_of

#: command line (after --fmu/--out) -> the JSON file it writes
RUNS = {
    "demo": ["demo", "--drives", "single-b0", "--loops", "semi", "--jobs", "1"],
    "reversal": ["reversal", "--drive", "single-b0", "--cycles", "2"],
    "lost-motion": ["lost-motion", "--drive", "single-b0", "--positions", "0", "--repeats", "1"],
    "iso230": ["iso230", "--drive", "single-b0", "--runs", "2", "--n-targets", "8"],
    "preload": ["preload", "--preloads", "1000"],
    "compare": ["compare", "--short", "--drives", "single-b0", "--loops", "semi"],
}


def _strict(text: str):
    def refuse(name):
        raise ValueError(f"non-strict JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


def _number_paths(value, path="") -> set:
    """Dotted paths of every number (not bool, not null) in a JSON document; lists add nothing to the path."""
    if isinstance(value, dict):
        return set().union(*(_number_paths(v, f"{path}.{k}" if path else k) for k, v in value.items()))
    if isinstance(value, list):
        return set().union(*(_number_paths(v, path) for v in value))
    return {path} if isinstance(value, (int, float)) and not isinstance(value, bool) else set()


@pytest.fixture(scope="module")
def documents(plant_fmu, tmp_path_factory):
    """Each command's JSON document, by command name."""
    out = tmp_path_factory.mktemp("commands")
    docs = {}
    for name, argv in RUNS.items():
        assert main([*argv, "--fmu", str(plant_fmu), "--out", str(out / name)]) == 0, name
        docs[name] = _strict((out / name / f"{name}.json").read_text())
    return docs


@pytest.mark.slow
@pytest.mark.parametrize("name", list(RUNS))
def test_every_numeric_field_has_its_unit(documents, name):
    doc = documents[name]
    units = doc["units"]
    numbers = _number_paths(doc)
    missing = [p for p in numbers if p not in units]
    assert not missing, f"{name}.json: no unit for {missing} (add a unit suffix or an entry in harness/units.py)"
    assert set(units) <= {path for path, _ in numeric_fields(doc)}  # no unit for a field the file does not have
    assert all(isinstance(u, str) and u for u in units.values())
    if name != "preload":  # the deprecated one-unit alias stays for this release
        assert doc["unit"] == "arcsec"


@pytest.mark.slow
def test_units_name_the_gains_times_and_plant_parameters(documents):
    units = documents["reversal"]["units"]
    # the industrial servo's settings (harness.units takes them from double_worm_drive.control)
    assert units["gains.kv"] == "1/s" and units["gains.speed_kp"] == "N.m.s/rad" and units["gains.servo_clock"] == "s"
    assert units["gains.feedforward.preload_force"] == "N" and units["gains.lowpass_frequency"] == "Hz"
    assert units["servo_design.speed_loop.sliding.phase_margin_deg"] == "deg"
    assert units["time_s"] == "s" and units["step_s"] == "s" and units["reversal_spike_arcsec"] == "arcsec"
    assert units["plant.mesh.backlash"] == "m" and units["plant.drive.mode"] == "1"
    assert units["plant.solver.internalStep"] == "s"
    rows = documents["compare"]["units"]
    assert rows["rows.lost_motion_arcsec"] == "arcsec" and rows["scope.positions"] == "rad"
    assert documents["iso230"]["units"]["A"] == "arcsec"
    assert documents["preload"]["units"]["rows.preload_N"] == "N"


def test_unit_lookup_order():
    assert unit_of("drives.double.best.gain.kv", "gain.kv") == KEY_UNITS["kv"] == "1/s"
    assert unit_of("rows.plant.motor.viscousDamping", "motor.viscousDamping") == "N.m.s/rad"
    assert unit_of("cost_weights.settling_s") == "arcsec/s"  # the path wins over the _s suffix
    assert unit_of("x.load_amplitude_Nm") == "N.m" and unit_of("stiffness_Nm_per_arcsec") == "N.m/arcsec"
    assert unit_of("colour") is None and unit_of("_s") is None


def test_a_refused_configuration_leaves_no_folder_and_an_unwritable_one_fails_first(plant_fmu, tmp_path, capsys,
                                                                                       monkeypatch):
    from harness.servo import drives

    def refuse(*args, **kwargs):
        raise ValueError("no servo for this plant")

    monkeypatch.setattr(drives, "make_config", refuse)
    out = tmp_path / "new" / "lost-motion"
    assert main(["lost-motion", "--fmu", str(plant_fmu), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no servo for this plant" in err[0]
    assert not (tmp_path / "new").exists()
    blocked = tmp_path / "file"
    blocked.write_text("")
    assert main(["lost-motion", "--fmu", str(plant_fmu), "--out", str(blocked / "x")]) == 2
    assert "cannot write to output folder" in capsys.readouterr().err


def test_a_jammed_positioning_run_says_so_and_an_ok_one_is_silent(capsys):
    from harness.commands import print_jam

    print_jam({"status": "ok", "largest_miss_arcsec": 3.0, "jam_limit_arcsec": 618.8})
    assert capsys.readouterr().out == ""
    print_jam({"status": "jammed", "largest_miss_arcsec": 1175000.0, "jam_limit_arcsec": 618.8})
    assert capsys.readouterr().out == ("jammed: the table stopped 1175000 arcsec from a target, beyond the 619 arcsec "
                                       "final approach; the figures are not positioning errors\n")
