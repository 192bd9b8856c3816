"""The demo and the CLI entry run (examples must not rot) and say what the mechanism does."""
import subprocess
import sys

import pytest

from harness.cli import main
from harness.experiments.demo import format_results, run_demo
from harness.units import ARCSEC_PER_RAD


@pytest.fixture(scope="module")
def demo_results(plant_fmu):
    return run_demo(plant_fmu)


def test_conventional_drive_loses_at_least_its_backlash(demo_results):
    conv = demo_results[0]
    gap = 2 * 10e-6 / (6e-3 * 192 / 2 * 0.9396926207859084) * ARCSEC_PER_RAD  # 2b / r_b2, iso6336 radii
    # the gap plus the elastic wind-up of the table friction (5 N.m) through the chain, a few % here
    assert gap <= conv["lost_motion_arcsec"] <= 1.1 * gap
    assert conv["meshA_contact_at_plus_minus"] == (-1, 1)


def test_preloaded_double_drive_has_no_gap_in_its_lost_motion(demo_results):
    conv, double, over = demo_results
    assert double["lost_motion_arcsec"] < 0.05 * conv["lost_motion_arcsec"]
    assert double["meshA_contact_at_plus_minus"] == (1, 1) and double["meshB_contact_at_plus_minus"] == (-1, -1)
    # two chains in parallel: stiffer than one
    assert double["stiffness_Nm_per_arcsec"] > 1.5 * conv["stiffness_Nm_per_arcsec"]
    # above the preload each mesh leaves its flank under one load direction
    assert over["meshA_contact_at_plus_minus"][0] != 1 and over["meshB_contact_at_plus_minus"][1] != -1
    assert "lost motion" in format_results(demo_results)


def test_cli_demo_prints_the_load_table_and_the_short_matrix(plant_fmu, capsys, tmp_path):
    import json
    out = tmp_path / "demo"
    assert main(["demo", "--fmu", str(plant_fmu), "--drives", "single-b5", "--loops", "semi", "--jobs", "1",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "double worm" in text and "single-b5" in text and "lost motion" in text
    assert (out / "demo-matrix.png").stat().st_size > 1000
    payload = json.loads((out / "demo.json").read_text())
    row = payload["matrix"][0]
    assert row["status"] == "ok" and len(payload["load_reversal"]) == 3
    # the matrix row's own raw data recompute its figure
    raw = row["raw"]["lost_motion"]
    assert row["lost_motion_arcsec"] == pytest.approx(raw["lost_motion_arcsec"])


@pytest.mark.parametrize("argv", [["demo", "--fmu", "/nonexistent/x.fmu"], ["nonsense"], ["demo", "--bogus"],
                                  ["compare", "--drives", "double,warp-drive"], ["compare", "--jobs", "0"],
                                  ["demo", "--loops", "open"]])
def test_cli_bad_input_is_one_line_and_exit_code_2(argv):
    proc = subprocess.run([sys.executable, "-m", "harness", *argv], capture_output=True, text=True)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr


def test_cli_lost_motion_writes_json_with_raw_data_and_a_plot(plant_fmu, tmp_path):
    import json
    out = tmp_path / "lm"
    assert main(["lost-motion", "--fmu", str(plant_fmu), "--drive", "single-b5", "--positions", "0",
                 "--repeats", "1", "--out", str(out)]) == 0
    payload = json.loads((out / "lost-motion.json").read_text())
    assert payload["drive"] == "single-b5" and payload["loop"] == "semi"
    assert len(payload["offsets_plus_side_arcsec"][0]) == 1 and "lost_motion_arcsec" in payload
    assert (out / "lost-motion.png").stat().st_size > 0


def test_cli_iso230_writes_raw_positions_that_recompute_the_metrics(plant_fmu, tmp_path):
    import json

    from harness.metrics.iso230 import evaluate
    out = tmp_path / "iso"
    assert main(["iso230", "--fmu", str(plant_fmu), "--drive", "single-b0", "--targets", "0,1.5",
                 "--runs", "2", "--out", str(out)]) == 0
    payload = json.loads((out / "iso230.json").read_text())
    again = evaluate(payload["deviations_up_arcsec"], payload["deviations_down_arcsec"])
    assert again["A"] == payload["A"] and again["B"] == payload["B"]
    assert (out / "iso230.png").stat().st_size > 0


@pytest.mark.parametrize("argv", [["lost-motion", "--repeats", "0"], ["iso230", "--runs", "1"],
                                  ["lost-motion", "--out", "/proc/forbidden"], ["iso230", "--targets", "a,b"],
                                  ["preload", "--preloads", "x"], ["preload", "--frequency", "0"]])
def test_cli_bad_experiment_arguments_exit_2(plant_fmu, argv, capsys):
    code = None
    try:
        code = main([*argv, "--fmu", str(plant_fmu)])
    except SystemExit as exc:  # argparse errors exit directly
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1


def test_cli_reversal_reports_spike_delay_and_rms(plant_fmu, tmp_path):
    import json
    out = tmp_path / "rev"
    assert main(["reversal", "--fmu", str(plant_fmu), "--drive", "single-b20", "--cycles", "2",
                 "--out", str(out)]) == 0
    payload = json.loads((out / "reversal.json").read_text())
    assert len(payload["spikes_arcsec"]) == 2 and len(payload["time_s"]) == len(payload["table_angle_arcsec"])
    gap = 2 * 20e-6 / 0.5412629495726833 * 180 * 3600 / 3.141592653589793
    # after a reversal the motor crosses the gap before the table follows: the spike is at least
    # half the gap (the table lags by b / r_b2 on each side) and the table waits out a dead time
    assert payload["reversal_spike_arcsec"] > 0.5 * gap and payload["reversal_delay_s"] > 0
    # the pre-0.2 keys remain, with the same values, for this release
    assert payload["spike_max_arcsec"] == payload["reversal_spike_arcsec"]
    assert (out / "reversal.png").stat().st_size > 0
