"""Elasto-plastic friction element (fmu_src/double_worm_drive/friction.py)."""
import math

from hypothesis import given, strategies as st

from double_worm_drive.friction import friction_force, return_map, stribeck_limit


def test_stribeck_limit_between_coulomb_and_static():
    assert stribeck_limit(0.0, 100.0, 0.05, 0.08, 0.01) == 100.0 * 0.08
    assert math.isclose(stribeck_limit(1.0, 100.0, 0.05, 0.08, 0.01), 5.0, rel_tol=1e-12)
    assert 5.0 < stribeck_limit(0.01, 100.0, 0.05, 0.08, 0.01) < 8.0


def test_stick_is_a_linear_spring_damper_and_slip_is_clipped():
    assert friction_force(1e-6, 0.0, 1e6, 10.0, 5.0) == 1.0
    assert friction_force(1e-6, 0.01, 1e6, 10.0, 5.0) == 1.1
    assert friction_force(1e-3, 0.0, 1e6, 10.0, 5.0) == 5.0
    assert friction_force(-1e-3, 0.0, 1e6, 10.0, 5.0) == -5.0


# limits below 1e-12 N would make limit / k subnormal, where floats lose their relative precision
@given(st.floats(-1e-3, 1e-3), st.floats(-1.0, 1.0), st.one_of(st.just(0.0), st.floats(1e-12, 1e3)))
def test_element_is_passive_and_return_map_respects_limit(strain, v, limit):
    """Power F v never falls below the spring's rate k e v while stuck (dissipation >= 0)."""
    k, c = 1e6, 50.0
    f = friction_force(strain, v, k, c, limit)
    assert abs(f) <= limit
    if abs(k * strain) <= limit:
        assert f * v - k * strain * v >= -1e-12 * (1 + abs(f * v))
    e = return_map(strain, k, limit)
    assert abs(k * e) <= limit * (1 + 1e-12)
    if abs(k * strain) <= limit:
        assert e == strain
