"""harness.campaigns.tuning: the linear design's margins, the cost, and where backlash limits the gains."""
import math

import pytest

from harness.servo.controllers import CascadeGains, PIDGains
from harness.cosim.backends import LocalBackend
from harness.campaigns.cost import W_SETTLE, W_SPIKE
from harness.campaigns.tuning import limit_cycle_map, linear_design, linear_metrics, refine_grid, refine_optimize

#: Frictionless table and worm mu_s = mu: backlash is then the only nonlinearity that can sustain hunting
#: (docs/tuning.md).
IDEAL = {"table.coulombTorque": 0.0, "table.staticTorque": 0.0, "worm.staticFrictionCoefficient": 0.06}


@pytest.mark.parametrize("drive,loop", [("single-b20", "semi"), ("double", "semi"), ("double", "full")])
def test_linear_design_meets_the_target_margins(drive, loop):
    d = linear_design(drive, loop)
    lin = d["linear"]
    assert lin["stable"] and lin["pm_deg"] >= 45.0 and lin["gm_dB"] >= 6.0
    assert lin["bandwidth_rad_s"] > 50.0


def test_scaling_the_whole_pid_lowers_the_gain_margin_by_exactly_20_log10():
    """L(z) -> k L(z): the gain margin drops by 20 log10 k, the crossover phase is unchanged at its new place."""
    d = linear_design("single-b20", "semi")
    g = PIDGains(**d["gains"])
    base = linear_metrics(d["plant"], "semi", g, 1e-3)
    k = 1.6
    scaled = linear_metrics(d["plant"], "semi", PIDGains(kp=k * g.kp, ki=k * g.ki, kd=k * g.kd, tf=g.tf), 1e-3)
    assert scaled["gm_dB"] == pytest.approx(base["gm_dB"] - 20 * math.log10(k), abs=0.05)


def test_a_pure_p_velocity_loop_is_not_flagged_unstable():
    """ki_v = 0: a static velocity gain, no spurious pole at z = 1 (python-control's ss(c2d(gain)) carries one)."""
    d = linear_design("single-b20", "full", params=IDEAL)
    g = CascadeGains(kv=0.5 * d["gains"]["kv"], kp_v=d["gains"]["kp_v"], ki_v=0.0)
    assert linear_metrics(d["plant"], "full", g, 1e-3)["stable"]


@pytest.mark.slow
def test_backlash_sustains_a_limit_cycle_where_the_linear_model_is_stable(plant_fmu):
    """Fully closed cascade at its linear design and one gap (20 um): the conventional drive hunts, the anti-backlash drive does not."""
    conv = limit_cycle_map("single-b20", "full", plant_fmu, [1.0], [1.0], LocalBackend(1), params=IDEAL)
    anti = limit_cycle_map("double-b20", "full", plant_fmu, [1.0], [1.0], LocalBackend(1), params=IDEAL)
    c, a = conv["table"].iloc[0], anti["table"].iloc[0]
    assert c["status"] == "ok" and a["status"] == "ok"
    assert c["lin.stable"] and a["lin.stable"]
    gap_arcsec = 2 * 20e-6 / 0.5413 * 206264.8  # 2b / r_b2
    assert c["limit_cycle"] and c["m.rest_amplitude_arcsec"] > 0.1 * gap_arcsec
    assert not a["limit_cycle"] and a["m.rest_amplitude_arcsec"] < 0.01
    assert anti["summary"]["max_bandwidth_without_limit_cycle_rad_s"] > 0
    assert math.isnan(conv["summary"]["max_bandwidth_without_limit_cycle_rad_s"])


@pytest.mark.slow
def test_grid_and_optimizer_refinement_score_by_the_documented_cost(plant_fmu):
    opts = {"n_targets": 1, "runs": 2, "sine_cycles": 2}
    g = refine_grid("single-b0", "semi", plant_fmu, [1.0, 1.5], [1.0], LocalBackend(1), options=opts)
    assert g["runs"] == 2 and len(g["table"]) == 2
    for _, row in g["table"].iterrows():
        assert row["status"] == "ok"
        settle = row["m.settling_time_s"] if math.isfinite(row["m.settling_time_s"]) else 1.0
        assert row["m.cost"] == pytest.approx(row["m.iso_A_arcsec"] + W_SPIKE * row["m.reversal_spike_arcsec"] + W_SETTLE * settle)
    admissible = g["table"][g["table"]["meets_margins"]]
    assert len(admissible) >= 1  # the linear design itself meets them
    assert g["best"]["m.cost"] == admissible["m.cost"].min()
    assert all(admissible["lin.pm_deg"] >= 45) and all(admissible["lin.gm_dB"] >= 6)
    o = refine_optimize("single-b0", "semi", plant_fmu, max_runs=2, options=opts)
    assert 1 <= o["runs"] <= 2
    assert o["best"]["m.cost"] == o["table"]["m.cost"].min()
    assert all(o["table"]["lin.pm_deg"] >= 45) and all(o["table"]["lin.gm_dB"] >= 6)
    # the optimiser's first point is the linear design, the same case as the grid's (1, 1)
    assert o["at_design"]["m.cost"] == pytest.approx(g["at_design"]["m.cost"])


def test_hunting_in_the_gap_is_not_mistaken_for_divergence(plant_fmu):
    """The energy-balance guard (docs/model.md "Integrator") against impacts at micro-joule energies.

    The conventional drive, fully closed at half the design kv and no velocity integral, hunts in its
    20 um gap at about 1e-4 J; a contact closing inside a step gave 2.6e-4 of the energy scale, which a
    first margin of 1e-4 refused at t = 1.408 s.  The run must finish and find the limit cycle.
    """
    from harness.campaigns.cases import Case
    from harness.campaigns.runner import run_experiment
    from harness.campaigns.tuning import linear_design
    from harness.cosim.master import Master

    design = linear_design("single-b20", "full", None, IDEAL, 1e-3)
    case = Case(drive="single-b20", loop="full", experiment="rest", controller=design["controller"],
                gains={"kv": 0.5 * design["gains"]["kv"], "ki_v": 0.0}, params=IDEAL, options={}, step=1e-3)
    with Master(plant_fmu) as master:
        metrics = run_experiment(master, case)
    assert metrics["limit_cycle"]
