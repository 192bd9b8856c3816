"""Quadrant-error compensation commissioned at one reversal acceleration (harness/campaigns/qec.py, ``tune --qec``).

The commissioning is a grid search on the co-simulated sine reversal; the checks are its
bookkeeping against independent runs of the same experiment, that the injection reaches the
servo, and that bad requests are refused before any run.
"""
import math
import subprocess
import sys

import pytest

from harness.campaigns.qec import commission_qec, reversal_acceleration
from harness.metrics.keys import REVERSAL_SPIKE


@pytest.fixture(scope="module")
def commissioned(plant_fmu):
    # scored at the commissioning frequency too: its "without" and "with" must repeat the grid's runs
    return commission_qec("double", "semi", plant_fmu, amplitudes=(0.0, 4e-3), times=(0.005,), frequency=0.5,
                          score_frequencies=(0.5, 1.0), cycles=2)


def test_the_best_pair_is_the_grid_minimum_and_scores_repeat_the_grid(commissioned):
    grid = {row["qec_amplitude_rad_s"]: row[REVERSAL_SPIKE] for row in commissioned["grid"]}
    assert set(grid) == {0.0, 4e-3}
    assert commissioned["best"][REVERSAL_SPIKE] == min(grid.values())
    again = commissioned["scored"][0]
    assert again["spike_without_arcsec"] == grid[0.0]  # the same run, deterministic
    assert again["spike_with_arcsec"] == commissioned["best"][REVERSAL_SPIKE]


def test_the_injection_reaches_the_servo(commissioned):
    grid = {row["qec_amplitude_rad_s"]: row[REVERSAL_SPIKE] for row in commissioned["grid"]}
    assert grid[4e-3] != grid[0.0]
    assert all(math.isfinite(v) and v > 0 for v in grid.values())


def test_reversal_acceleration_of_a_sine():
    # A w^2 at the reversal of A sin(w t): 0.5 deg at 0.5 Hz
    assert reversal_acceleration(math.radians(0.5), 0.5) == pytest.approx(math.radians(0.5) * math.pi ** 2)
    c = {"amplitude_deg": 0.5, "frequency_Hz": 0.5}
    assert reversal_acceleration(math.radians(c["amplitude_deg"]), 2 * c["frequency_Hz"]) == pytest.approx(
        4 * reversal_acceleration(math.radians(0.5), 0.5))


@pytest.mark.parametrize("kwargs, text", [({"amplitudes": (-1e-3,)}, "amplitude"), ({"times": ()}, "decay"),
                                          ({"score_frequencies": (500.0,)}, "top speed")])
def test_bad_requests_are_refused_before_any_run(kwargs, text, tmp_path):
    with pytest.raises(ValueError, match=text):
        commission_qec("double", "semi", tmp_path / "no-such.fmu", **kwargs)


def test_cli_refuses_a_baseline_with_qec_in_one_line(plant_fmu, tmp_path):
    # a built FMU, so that the refusal tested is the servo's, on a clean checkout too (no dist/)
    result = subprocess.run([sys.executable, "-m", "harness", "tune", "--qec", "--controller", "pid", "--fmu",
                             str(plant_fmu), "--out", str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "--qec" in lines[0], result.stderr
