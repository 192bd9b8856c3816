"""Preload sufficiency (harness/experiments/: preload_sweep, analytic_min_preload)."""
import pytest

from harness.experiments.preload import analytic_min_preload, preload_sweep
from harness.cosim.master import Master
from double_worm_drive.model import DriveModel


def test_closed_form_mesh_preload_matches_the_assembly_state():
    """P0 = gamma (F_0 - F_gap): checked against the model's assembly solve at two preloads."""
    params = {"drive.mode": 1, "mesh.backlash": 10e-6}
    a = analytic_min_preload(params, 0.0)
    for f0 in (800.0, 2000.0):
        p0 = DriveModel({**params, "preload.assemblyForce": f0}).outputs()["meshA.force"]
        # the closed form neglects the thread friction's axial component (tan^2 lambda ~ 0.3 %)
        assert p0 == pytest.approx(a["mesh_preload_per_assembly_force"] * (f0 - a["gap_closing_force_N"]), rel=5e-3)


def test_preload_below_the_estimate_separates_and_above_it_holds(plant_fmu):
    steady, dist = -400.0, 200.0
    analytic = analytic_min_preload({"drive.mode": 1, "mesh.backlash": 10e-6}, abs(steady) + dist)["analytic_preload_N"]
    with Master(plant_fmu) as master:
        result = preload_sweep(master, [0.93 * analytic, 1.05 * analytic], steady, dist)
    low, high = result["rows"]
    assert low["mesh_separated"] and low["lost_motion_arcsec"] > result["threshold_arcsec"]
    assert not high["mesh_separated"] and high["lost_motion_arcsec"] < result["threshold_arcsec"]
    assert result["smallest_sufficient_preload_N"] == pytest.approx(1.05 * analytic)
