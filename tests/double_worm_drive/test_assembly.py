"""Property-based: random parameter sets inside the documented ranges never crash or go non-finite;
draws outside the ranges always give the clean ValueError."""
import math

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from double_worm_drive.model import DriveModel
from double_worm_drive.parameters import SPECS

DEG = math.pi / 180


@st.composite
def parameter_sets(draw):
    mu = draw(st.floats(0.0, 0.15))
    coulomb = draw(st.floats(0.0, 20.0))
    return {
        "drive.mode": draw(st.sampled_from([0, 1])),
        "preset": draw(st.sampled_from(["paper", "iso6336"])),
        "gear.pinionInertia": draw(st.floats(3e-3, 0.3)),
        "table.inertia": draw(st.floats(5.0, 500.0)),
        "mesh.backlash": draw(st.floats(0.0, 50e-6)),
        "mesh.dampingRatio": draw(st.floats(0.0, 0.5)),
        "mesh.dampingInGap": draw(st.booleans()),
        "mesh.energyConsistent": draw(st.booleans()),
        "worm.leadAngle": draw(st.floats(1 * DEG, 30 * DEG)),
        "worm.frictionCoefficient": mu,
        "worm.staticFrictionCoefficient": mu + draw(st.floats(0.0, 0.05)),
        "worm.ratio": draw(st.floats(10.0, 100.0)),
        "worm.meshStiffness": draw(st.floats(5e7, 5e8)),
        "worm.axialStiffness": draw(st.floats(5e6, 1e8)),
        "worm.backlash": draw(st.floats(0.0, 20e-6)),
        "preload.assemblyForce": draw(st.floats(0.0, 5000.0)),
        "table.coulombTorque": coulomb,
        "table.staticTorque": coulomb + draw(st.floats(0.0, 5.0)),
    }


@settings(max_examples=int(__import__("os").environ.get("DWD_HYPOTHESIS_EXAMPLES", "25")), deadline=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(parameter_sets(), st.floats(-5.0, 5.0), st.floats(-5.0, 5.0), st.floats(-500.0, 500.0))
def test_random_valid_parameters_give_finite_outputs(params, ta, tb, tl):
    model = DriveModel(params)
    model.set_inputs(ta, tb, tl)
    for _ in range(5):
        model.advance(1e-3)
    out = model.outputs()
    assert all(math.isfinite(v) for v in out.values()), out


REAL_BOUNDED = [s for s in SPECS.values() if s.kind == "Real" and (s.low is not None or s.high is not None)]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(REAL_BOUNDED), st.floats(1e-6, 1e6), st.booleans())
def test_out_of_range_draws_always_give_the_clean_error(spec, excess, below):
    # beyond the bound by at least 1e-9 of it: 1e11 + 1e-6 rounds back to the bound 1e11
    if below and spec.low is not None:
        value = spec.low - max(excess, 1e-9 * abs(spec.low))
    elif spec.high is not None:
        value = spec.high + max(excess, 1e-9 * abs(spec.high))
    else:
        value = spec.low - max(excess, 1e-9 * abs(spec.low))
    with pytest.raises(ValueError) as info:
        DriveModel({spec.name: value})
    assert spec.name in str(info.value) and "allowed" in str(info.value)


def test_gaps_that_do_not_overlap_still_assemble_and_settle():
    """A weak preload, no worm backlash and the paper's 1.54 mm STE: no force-free position exists
    (hypothesis found it).  The drive starts midway between the contact limits and stays finite."""
    params = {"drive.mode": 1, "preset": "paper", "gear.pinionInertia": 0.25, "table.inertia": 5.0,
              "mesh.backlash": 1.956575409494646e-05, "mesh.dampingRatio": 0.0, "mesh.energyConsistent": False,
              "worm.leadAngle": 0.5, "worm.frictionCoefficient": 0.0, "worm.staticFrictionCoefficient": 0.0,
              "worm.ratio": 10.0, "worm.meshStiffness": 5e7, "worm.axialStiffness": 5e6, "worm.backlash": 0.0,
              "preload.assemblyForce": 102.0, "table.coulombTorque": 0.0, "table.staticTorque": 0.0}
    model = DriveModel(params)
    for _ in range(20):
        model.advance(1e-3)
    assert all(math.isfinite(v) for v in model.outputs().values())
