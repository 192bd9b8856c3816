"""Comparison matrix (harness.experiments.matrix): rows, failures as rows, jammed and diverged cells, formatting."""
import json
import math
import re

from harness.cosim.master import Master, SimulationError
from harness.experiments.matrix import (MatrixScope, cell_mark, compare, diverged, finished, format_matrix,
                                        measure_cell)
from harness.metrics.keys import REVERSAL
from harness.strict_json import strict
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


# --- cells that are not measurements -----------------------------------------------------------------


def _held_table(monkeypatch):
    """Every cell's table held by a breakaway torque no motor overcomes: its positioning runs jam."""
    import harness.experiments.matrix as matrix

    def config(*args, **kwargs):
        c = make_config(*args, **kwargs)
        c.plant.update({"table.coulombTorque": 1e6, "table.staticTorque": 1e6})
        return c

    monkeypatch.setattr(matrix, "make_config", config)


def test_a_jammed_cell_keeps_its_raw_figure_under_its_own_key(plant_fmu, monkeypatch):
    _held_table(monkeypatch)
    with Master(plant_fmu) as master:
        row = measure_cell(master, "single-b5", "semi", TINY)
    assert row["status"] == "jammed" and finished(row)
    assert row["experiment_status"] == {"lost_motion": "jammed", "reversal": "ok", "load_reversal": "ok"}
    assert row["lost_motion_arcsec"] is None
    raw = row["raw_figures"]["lost_motion_arcsec"]
    assert raw == row["raw"]["lost_motion"]["lost_motion_arcsec"] and math.isfinite(raw)
    assert re.match(r"lost_motion: the table stopped 3\d{4} arcsec from a target, beyond the 619 arcsec", row["status_reason"])
    assert row["reversal_spike_arcsec"] is not None  # the reversal ran and is a figure of its own
    assert json.loads(json.dumps(strict(row), allow_nan=False))["status"] == "jammed"


def _marked_rows():
    ok = {"drive": "double", "loop": "semi", "status": "ok", "lost_motion_arcsec": -4.07,
          "reversal_spike_arcsec": 95.06, "reversal_delay_s": 0.107, "reversal_rms_arcsec": 17.69,
          "iso_A_arcsec": 9.35, "iso_B_arcsec": 5.82, "iso_R_arcsec": 8.70,
          "experiment_status": {"lost_motion": "ok", "reversal": "ok", "iso230": "ok"}}
    jam = {**ok, "drive": "ebias-b20", "status": "jammed", "lost_motion_arcsec": -26.84,
           "iso_A_arcsec": None, "iso_B_arcsec": None, "iso_R_arcsec": None,
           "raw_figures": {"iso_A_arcsec": 2093304.85},
           "experiment_status": {"lost_motion": "ok", "reversal": "ok", "iso230": "jammed"}}
    div = {**ok, "drive": "double-b0", "status": "diverged", **dict.fromkeys(REVERSAL),
           "experiment_status": {"lost_motion": "ok", "reversal": "diverged", "iso230": "ok"}}
    return ok, jam, div


def test_tables_mark_jammed_and_diverged_figures_and_explain_the_mark():
    ok, jam, div = _marked_rows()
    text = format_matrix([ok, jam, div])
    lines = text.splitlines()
    jam_line = next(x for x in lines if x.startswith("ebias-b20"))
    assert jam_line.split()[2:] == ["-26.84", "95.06", "107", "17.69", "—", "—", "jammed", "jammed", "jammed"]
    div_line = next(x for x in lines if x.startswith("double-b0"))
    assert div_line.split()[2:] == ["-4.07", "diverged", "diverged", "diverged", "—", "—", "9.35", "5.82", "8.70"]
    assert "2093304" not in text  # the raw figure is in the JSON, not the table
    assert any(x.startswith("jammed: the table stopped farther from a target than the final approach (3 mrad, "
                            "619 arcsec)") for x in lines)
    assert any(x.startswith("diverged: the FMU refused a step") for x in lines)
    md = format_matrix([ok, jam], markdown=True)
    assert "| ebias-b20 | semi | -26.84 | 95.06 | 107 | 17.69 | — | — | jammed | jammed | jammed |" in md
    assert md.splitlines()[-1].startswith("jammed: ") and "diverged:" not in md
    assert "jammed" not in format_matrix([ok])  # no mark, no note


def test_cell_mark_and_finished():
    ok, jam, div = _marked_rows()
    assert cell_mark(ok, "iso_A_arcsec") is None and cell_mark(jam, "lost_motion_arcsec") is None
    assert cell_mark(jam, "iso_R_arcsec") == "jammed" and cell_mark(div, "reversal_delay_s") == "diverged"
    assert cell_mark({"status": "error: x"}, "lost_motion_arcsec") == "failed"
    assert [finished(r) for r in (ok, jam, div, {"status": "error: x"})] == [True, True, False, False]


def test_a_step_refused_by_the_divergence_guard_is_a_diverged_cell(plant_fmu, monkeypatch):
    import harness.experiments.matrix as matrix

    def refused(*args, **kwargs):
        raise SimulationError("FMU call failed at step 12 (t = 0.012 s): fmi2DoStep failed; FMU log: [error] state "
                              "diverged within the step (internal step 4.000e-05 s)", 12, 0.012, [])

    monkeypatch.setattr(matrix, "reversal", refused)
    with Master(plant_fmu) as master:
        row = measure_cell(master, "single-b0", "semi", TINY)
    assert row["status"] == "diverged" and not finished(row)
    assert row["experiment_status"] == {"lost_motion": "ok", "reversal": "diverged", "load_reversal": "ok"}
    assert row["reversal_spike_arcsec"] is None and row["lost_motion_arcsec"] is not None
    assert "reversal: FMU call failed at step 12" in row["status_reason"]
    assert not diverged(SimulationError("FMU initialization failed: diverged", None, None, []))
    assert not diverged(SimulationError("FMU call failed at step 3: fmi2DoStep failed", 3, 0.003, ["[error] bad input"]))
    assert diverged(SimulationError("FMU call failed at step 3", 3, 0.003, ["[error] state diverged within the step"]))


def test_any_other_failure_stays_an_error_row(plant_fmu, monkeypatch):
    import harness.experiments.matrix as matrix

    def fails(*args, **kwargs):
        raise SimulationError("FMU call failed at step 3: fmi2DoStep failed; FMU log: [error] bad input", 3, 0.003, [])

    monkeypatch.setattr(matrix, "reversal", fails)
    with Master(plant_fmu) as master:
        row = measure_cell(master, "single-b0", "semi", TINY)
    assert row["status"].startswith("error: FMU call failed at step 3") and not finished(row)


def test_the_divergence_text_is_what_the_plant_logs():
    """matrix.DIVERGENCE_LOG starts every divergence message of the model (the C FMU logs it word for word)."""
    from double_worm_drive.integrator import divergence_message
    from harness.experiments.matrix import DIVERGENCE_LOG, diverged_status

    for unbalanced in (False, True):
        assert divergence_message(1e-5, 1e4, unbalanced).startswith(DIVERGENCE_LOG)
        assert diverged_status("error: SimulationError: ...; FMU log: [error] " + divergence_message(1e-5, 1e4, unbalanced))
    assert diverged_status("diverged") and not diverged_status("ok") and not diverged_status("error: bad input")


def test_backlash_compensated_cells_exist_semi_closed_on_the_industrial_servo_only():
    from harness.experiments.matrix import cells_of

    cells = cells_of(["single-b20", "single-b20-bc"], ["semi", "full"], [None, "pid", "industrial"])
    bc = [c for c in cells if c[0] == "single-b20-bc"]
    assert bc == [("single-b20-bc", "semi", None), ("single-b20-bc", "semi", "industrial")]
    assert len([c for c in cells if c[0] == "single-b20"]) == 6
