"""ISO 230-2 evaluation against a hand-computed example (harness/metrics/iso230.py)."""
import math

import numpy as np
import pytest

from harness.metrics.iso230 import evaluate, rotary_targets

# Hand computation (formulas of ISO 230-2:2014, Test code for machine tools - Part 2, clauses 2-3, coverage factor 2):
# target 1: up 1,2,3 -> mean 2, s 1; down 0,-1,-2 -> mean -1, s 1; B1 = 3, R1 = max(2+2+3, 4, 4) = 7
# target 2: up 4,4,4 -> mean 4, s 0; down 2,3,4 -> mean 3, s 1; B2 = 1, R2 = max(0+2+1, 0, 4) = 4
# axis: B = 3, mean B = 2, R = 7, E = 4 - (-1) = 5, E_up = 2, E_down = 4, M = 3.5 - 0.5 = 3,
#       A = max(2+2, 4+0, -1+2, 3+2) - min(2-2, 4-0, -1-2, 3-2) = 5 - (-3) = 8, A_up = 4, A_down = 8
UP = [[1, 2, 3], [4, 4, 4]]
DOWN = [[0, -1, -2], [2, 3, 4]]


def test_hand_computed_example_exactly():
    r = evaluate(UP, DOWN)
    np.testing.assert_array_equal(r["mean_up"], [2, 4])
    np.testing.assert_array_equal(r["mean_down"], [-1, 3])
    np.testing.assert_array_equal(r["mean"], [0.5, 3.5])
    np.testing.assert_array_equal(r["B_i"], [3, 1])
    np.testing.assert_array_equal(r["s_up"], [1, 0])
    np.testing.assert_array_equal(r["s_down"], [1, 1])
    np.testing.assert_array_equal(r["R_i"], [7, 4])
    expected = {"B": 3, "B_mean": 2, "R": 7, "R_up": 4, "R_down": 4, "E": 5, "E_up": 2, "E_down": 4,
                "M": 3, "A": 8, "A_up": 4, "A_down": 8}
    assert {k: r[k] for k in expected} == expected


def test_bad_shapes_and_values_are_rejected():
    with pytest.raises(ValueError):
        evaluate([[1, 2]], [[1, 2, 3]])
    with pytest.raises(ValueError):
        evaluate([[1]], [[1]])
    with pytest.raises(ValueError):
        evaluate([[1, math.nan]], [[1, 2]])


def test_rotary_targets_include_cardinal_angles_and_are_irregular():
    t = np.degrees(rotary_targets(9))
    assert len(t) == 9
    for cardinal in (0, 90, 180, 270):
        assert np.any(np.isclose(t, cardinal))
    gaps = np.diff(np.append(t, 360))
    assert gaps.min() >= 10 and np.ptp(gaps) > 5  # not evenly spaced
