"""Report tables of the tuning command (harness.campaigns.tables): diverged map points are marked, not hidden."""
import pandas as pd

from harness.campaigns.tables import limit_cycle_rows

SUMMARY = {"points": 4, "linearly_stable": 3, "limit_cycles": 1, "limit_cycles_in_stable_region": 0,
           "min_amplitude_stable_arcsec": 0.002, "max_bandwidth_stable_rad_s": 300.0,
           "max_bandwidth_without_limit_cycle_rad_s": 250.0,
           "max_bandwidth_with_margins_without_limit_cycle_rad_s": 200.0}


def _map(statuses):
    return {"design": {"drive": "double-b20"}, "summary": SUMMARY, "table": pd.DataFrame({"status": statuses})}


def test_a_map_with_diverged_points_says_how_many_under_the_table():
    diverged = ("error: SimulationError: FMU call failed at step 9 (t = 0.009 s): fmi2DoStep failed; FMU log: "
                "[error] state diverged within the step (internal step 1.075e-05 s)")
    lines = limit_cycle_rows([_map(["ok", diverged, diverged, "error: RuntimeError: no FMU"])])
    assert lines[2].startswith("| double-b20 | 4 | 3 | 1 (0) |")
    assert lines[-1].startswith("diverged (double-b20: 2 point(s)): the FMU refused a step with its divergence guard")
    assert limit_cycle_rows([_map(["ok"] * 4)])[-1].startswith("| double-b20 |")  # no note without a mark
