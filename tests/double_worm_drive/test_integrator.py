"""Fixed-step integration: step rule, communication-step independence, divergence and bad input."""
import math

import pytest

from double_worm_drive.integrator import STEP_RULE_BASE, STEP_RULE_FACTOR, DivergenceError
from double_worm_drive.model import DriveModel
from double_worm_drive.parameters import value_text


def test_step_rule_divides_one_millisecond_and_respects_the_accuracy_bound():
    for preset in ("paper", "iso6336"):
        for mode in (0, 1):
            model = DriveModel({"preset": preset, "drive.mode": mode})
            assert model.h * model.omega_max <= STEP_RULE_FACTOR * (1 + 1e-12)
            n = STEP_RULE_BASE / model.h
            assert abs(n - round(n)) < 1e-9
            # not needlessly small: one more sub-step per millisecond would break the bound
            assert STEP_RULE_BASE / (round(n) - 1) * model.omega_max > STEP_RULE_FACTOR


def test_user_step_overrides_the_rule():
    assert DriveModel({"solver.internalStep": 2e-6}).h == 2e-6


@pytest.mark.parametrize("mode", [0, 1])
def test_results_do_not_depend_on_the_communication_step(mode):
    """Same internal step, inputs held constant: bit-identical states for 0.1, 1 and 5 ms."""
    states = []
    for comm in (1e-4, 1e-3, 5e-3):
        model = DriveModel({"drive.mode": mode, "solver.internalStep": 1e-5})
        model.set_inputs(0.5, -0.3, -20.0)
        for _ in range(int(round(0.02 / comm))):
            model.advance(comm)
        states.append(model.get_state())
    assert states[0] == states[1] == states[2]


def test_a_step_that_is_not_a_multiple_is_split_evenly():
    model = DriveModel({"solver.internalStep": 1e-5})
    n, h = model.substeps(1.234e-4)
    assert n == 13 and math.isclose(n * h, 1.234e-4, rel_tol=1e-15)
    n, h = model.substeps(10.0)  # a very large step is subdivided, not refused
    assert n == 1_000_000 and h == 1e-5


@pytest.mark.parametrize("step", [0.0, -1e-3, float("nan"), float("inf")])
def test_non_positive_or_non_finite_communication_step_is_an_error(step):
    with pytest.raises(ValueError, match="step"):
        DriveModel().advance(step)


@pytest.mark.parametrize("value", [float("nan"), float("inf"), -float("inf")])
def test_non_finite_input_is_an_error(value):
    model = DriveModel()
    with pytest.raises(ValueError, match="table.loadTorque"):
        model.set_inputs(0.0, 0.0, value)


def test_an_internal_step_beyond_the_rk4_stability_limit_is_rejected_with_the_limit():
    """Classical RK4 is stable on the imaginary axis for |h omega| <= 2 sqrt(2) (Hairer & Wanner,
    Solving ODEs II, section IV.2); beyond it the stiffest mode grows, friction or not."""
    omega_max = DriveModel().omega_max
    limit = 2 * math.sqrt(2) / omega_max
    assert DriveModel({"solver.internalStep": 0.999 * limit}).h == 0.999 * limit
    with pytest.raises(ValueError, match="solver.internalStep") as info:
        DriveModel({"solver.internalStep": 1e-3})
    assert value_text(limit) in str(info.value)


def test_divergence_is_detected_and_the_state_restored():
    model = DriveModel()
    model.h = 10 * 2.8 / model.omega_max  # past the initialization check: the run-time guard must catch it
    model.set_inputs(1.0, 0.0, 0.0)
    before = model.get_state()
    with pytest.raises(DivergenceError, match="internal step"):
        for _ in range(100):
            before = model.get_state()
            model.advance(1e-3)
    assert model.get_state() == before
    assert all(math.isfinite(v) for v in model.outputs().values())


def _energy_excess_per_step(model, torques, steps, step=1e-3):
    """E1 - E0 - W [J] of each communication step (W: torque x travel, exact with the inputs held)."""
    from double_worm_drive.layout import TABLE, position

    lay = model.layout
    coords = [position(c.phi) for c in lay.chains] + [position(TABLE)]
    excess = []
    for i in range(steps):
        ta, tb, tl = torques(i * step)
        model.set_inputs(ta, tb, tl)
        x0, e0 = model.state, model.energy()
        model.advance(step)
        x1, e1 = model.state, model.energy()
        work = sum(t * (x1[j] - x0[j]) for t, j in zip([ta, tb][:len(lay.chains)] + [tl], coords))
        excess.append(e1 - e0 - work)
    return excess


@pytest.mark.parametrize("mode", [1, 0])
def test_a_stable_step_with_friction_never_gains_energy(mode):
    """Passivity: friction, damping and the contact-only mesh damping only dissipate, so with the inputs
    held over a step E1 - E0 <= W (the energy balance the run-time guard relies on).  The work here is
    computed from the state, independently of ``equations.input_work``."""
    model = DriveModel({"drive.mode": mode})
    excess = _energy_excess_per_step(
        model, lambda t: (3 * math.sin(20 * t), 3 * math.sin(20 * t), 200 * math.sin(7 * t)), 300)
    scale = max(abs(model.energy()), 1e-9)
    assert max(excess) <= 1e-9 * scale, max(excess)


@pytest.mark.parametrize("internal_step", [lambda limit: 1.5 * limit, lambda limit: 1e-3], ids=["1.5x-limit", "1ms"])
def test_divergence_held_bounded_by_friction_is_caught_by_the_energy_balance(internal_step):
    """Issue: with friction the state of an unstable run stays bounded while its energy explodes.

    Past the initialization check, at 1.5 times RK4's limit 2 sqrt(2) / omega_max and at the issue's
    1 ms internal step, with no input at all, the drive must be stopped for gaining energy within
    10 ms, before the table has moved 0.01 deg or any state entry nears the magnitude bound, and
    the state before the step kept.  (Between 1 and 1.5 times the limit friction can hold the
    excess below the guard's margin; initialization refuses those steps.)
    """
    model = DriveModel()
    model.h = internal_step(2 * math.sqrt(2) / model.omega_max)
    with pytest.raises(DivergenceError, match="energy rose above its start value") as info:
        for _ in range(10):
            before = model.get_state()
            model.advance(1e-3)
    assert model.get_state() == before
    assert max(abs(v) for v in model.state) < 1e-3 * 1e8  # far from the magnitude bound
    assert abs(model.outputs()["table.angle"]) < math.radians(0.01)
    assert "2.8/omega_max" in str(info.value)


# --- issue 21: bounded work per call and per simulated second ------------------------------------------

def test_a_step_beyond_max_substeps_is_refused_before_any_work():
    """doStep(1e300) wrapped a C long to nothing and doStep(1e20) never returned; both must be refused."""
    from double_worm_drive import integrator

    model = DriveModel()
    n, _h = model.substeps(integrator.MAX_SUBSTEPS * model.h)  # the largest step taken
    assert n == integrator.MAX_SUBSTEPS
    for step in (integrator.MAX_SUBSTEPS * model.h * 1.001, 1e20, 1e300, 1.7e308):
        with pytest.raises(ValueError, match="MAX_SUBSTEPS"):
            model.substeps(step)
        before = model.state
        with pytest.raises(ValueError, match="MAX_SUBSTEPS"):
            model.advance(step)
        assert model.state == before


@pytest.mark.parametrize("values, cause", [
    ({"solver.internalStep": 5e-8}, "MAX_STEP_RATE"),      # 2e7 internal steps per simulated second
    ({"motor.inertia": 1e-9}, "MAX_STEP_RATE"),            # a stiffest mode far above a machine's
    ({"worm.frictionStiffness": 5e-324}, "energy of the start state nan J is not finite"),
])
def test_unusable_step_rules_and_start_states_are_refused(values, cause):
    with pytest.raises(ValueError, match=cause):
        DriveModel(values)


@pytest.mark.parametrize("name", ["table.inertia", "table.frictionStiffness", "worm.meshStiffness",
                                  "worm.axialStiffness", "worm.frictionStiffness", "custom.meanStiffness",
                                  "gear.pinionInertia", "motor.inertia", "worm.axialMass", "worm.wheelInertia"])
def test_stiffnesses_and_inertias_have_physical_upper_bounds(name):
    from double_worm_drive.parameters import SPECS

    spec = SPECS[name]
    assert spec.high is not None and spec.default < spec.high
    with pytest.raises(ValueError, match=f"parameter {name} = .* out of range"):
        DriveModel({name: spec.high * 10.0})
