"""Force-element helpers against direct evaluation (double_worm_drive.elements)."""
import math
import random

import pytest

from double_worm_drive.elements import angle_multiples, phase_shifted

ULP = 2.0 ** -52  # unit in the last place of 1.0


@pytest.mark.parametrize("scale", [1.0, 1e3, 1e5])
def test_angle_multiples_stay_within_a_few_ulp_of_libm(scale):
    """sin(n psi), cos(n psi) by angle addition against libm at n psi.

    psi is a multiple of 2^-20 below 2^40 x 2^-20, so n psi (n <= 3) is exact in double
    precision and libm's sin(n psi) is within 1 ulp of the true value.  Each addition step
    of the recurrence adds at most ~4 ulp (two rounded products, a rounded sum, the inputs'
    own 1 ulp), so the bound is (8 n + 1) ulp of 1.
    """
    rng = random.Random(7)
    for _ in range(20000):
        psi = rng.randint(-int(scale * 2 ** 20), int(scale * 2 ** 20)) / 2 ** 20
        sines, cosines = angle_multiples(psi, 3)
        for n in (1, 2, 3):
            assert abs(sines[n - 1] - math.sin(n * psi)) <= (8 * n + 1) * ULP
            assert abs(cosines[n - 1] - math.cos(n * psi)) <= (8 * n + 1) * ULP
    assert angle_multiples(0.7, 1) == ([math.sin(0.7)], [math.cos(0.7)])  # harmonic 1 is libm's own


def test_phase_shift_is_exact_at_zero_and_a_rotation_otherwise():
    x = 1.234
    assert phase_shifted(math.sin(x), math.cos(x), 0.0) == (math.sin(x), math.cos(x))
    s, c = phase_shifted(math.sin(x), math.cos(x), 0.5)
    assert s == pytest.approx(math.sin(x + 0.5), abs=4 * ULP)
    assert c == pytest.approx(math.cos(x + 0.5), abs=4 * ULP)
