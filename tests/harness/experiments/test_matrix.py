"""Comparison matrix (harness.experiments.matrix): rows, failures as rows, formatting."""
import math


from harness.cosim.master import Master
from harness.experiments.matrix import MatrixScope, compare, format_matrix, measure_cell
from harness.experiments.positioning import lost_motion
from harness.servo.defaults import DEFAULT_CONTROLLER, SERVO_CLOCK
from harness.servo.drives import make_config

TINY = MatrixScope(positions=(math.radians(10.0),), repeats=1, sine_cycles=2, iso_targets=None)


def test_a_failing_cell_is_a_row_and_the_others_still_run(plant_fmu):
    rows = compare(plant_fmu, drives=["single-b0", "no-such-drive"], loops=["semi"], scope=TINY)
    assert [r["drive"] for r in rows] == ["single-b0", "no-such-drive"]
    ok, bad = rows
    assert ok["status"] == "ok" and bad["status"].startswith("error:") and "no-such-drive" in bad["status"]
    text = format_matrix(rows)
    assert "no-such-drive" in text and "error" in text
    with Master(plant_fmu) as master:
        assert measure_cell(master, "single-b0", "open", TINY)["status"].startswith("error: loop must be")
    md = format_matrix(rows, markdown=True)
    assert md.splitlines()[1].startswith("|---")


def test_a_cell_equals_the_experiments_run_by_hand(plant_fmu):
    """measure_cell is the experiments under the matrix servo, nothing else (deterministic plant)."""
    with Master(plant_fmu) as master:
        row = measure_cell(master, "single-b5", "full", TINY)
    controller = DEFAULT_CONTROLLER["full"]
    with Master(plant_fmu) as master:
        by_hand, _ = lost_motion(master, make_config("single-b5", "full", controller=controller),
                                 list(TINY.positions), repeats=1)
    assert row["status"] == "ok" and row["controller"] == "industrial" and row["step_s"] == SERVO_CLOCK
    assert row["lost_motion_arcsec"] == by_hand["lost_motion_arcsec"]


def test_worker_processes_give_the_same_rows(plant_fmu):
    serial = compare(plant_fmu, drives=["single-b0"], loops=["semi", "full"], scope=TINY)
    parallel = compare(plant_fmu, drives=["single-b0"], loops=["semi", "full"], scope=TINY, jobs=2)
    for a, b in zip(serial, parallel):
        assert a["lost_motion_arcsec"] == b["lost_motion_arcsec"]
        assert a["reversal_rms_arcsec"] == b["reversal_rms_arcsec"]
