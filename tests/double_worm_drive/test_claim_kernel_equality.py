"""Claim: the compiled C kernel steps the plant bit for bit like the pure-Python model.

The reference is the pure-Python model itself (equations.py with elements.py,
friction.py and integrator.py), not a hard-coded number: both paths start
from the same ``DriveModel`` state, take the same inputs and the same
internal step, and after every communication step the states, the slip
positions and every output of ``equations.outputs`` (keys and value types
included) must be identical to the last bit (``-0.0`` and ``0.0`` count as
different).  Divergence must be identical too: either both raise
``DivergenceError`` with the same message, or neither does.

Random configurations cover both drive modes, the three presets, rigid and
compliant worm stages, friction on and off (mu_s = 0, T_s = 0), backlash on
the gear and worm meshes, zero and non-zero STE harmonics (custom preset)
and both mesh switches, driven by piecewise-constant motor torques up to
+-20 N.m and table loads up to +-3000 N.m that cross stick-slip, flank
changes and preload separation.
"""
from __future__ import annotations

import math
import struct
import sys

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from double_worm_drive import equations, integrator
from double_worm_drive.compiled import CompiledStepper, load_kernel
from harness.fmu_build.toolchain import KernelBuildError, build_kernel
from double_worm_drive.integrator import DivergenceError
from double_worm_drive.model import DriveModel
from double_worm_drive.parameters import DEG, SPECS

from tests.double_worm_drive.conftest import examples  # DWD_HYPOTHESIS_EXAMPLES: the long run

COMM_STEP = 1e-3
#: Floor of the internal step in the random examples, to keep each one short.
MIN_INTERNAL_STEP = 1e-5


@pytest.fixture(scope="module")
def kernel(tmp_path_factory):
    try:
        path = build_kernel(tmp_path_factory.mktemp("drive_kernel"))
    except KernelBuildError as exc:
        if "no C compiler" in str(exc):
            pytest.skip(str(exc))
        raise
    return load_kernel(path)


# --- bit-level comparison --------------------------------------------------------
def _bits(v):
    """A value's type and exact bits (floats by their IEEE 754 encoding)."""
    return (type(v).__name__, struct.pack("<d", v) if isinstance(v, float) else v)


def _assert_identical(python, compiled, what):
    assert len(python) == len(compiled), what
    diff = [i for i, (a, b) in enumerate(zip(python, compiled)) if _bits(a) != _bits(b)]
    assert not diff, f"{what} differ at {diff}: python {[python[i] for i in diff]} compiled {[compiled[i] for i in diff]}"


def _assert_outputs_identical(python: dict, compiled: dict):
    assert python.keys() == compiled.keys()
    for name, a in python.items():
        b = compiled[name]
        if name == "system.energy" and sys.version_info >= (3, 12):
            # Python 3.12's sum() compensates rounding; the kernel adds left to right as 3.11 does
            assert math.isclose(a, b, rel_tol=1e-12, abs_tol=0.0), name
            continue
        assert _bits(a) == _bits(b), f"{name}: python {a!r} compiled {b!r}"


def _run_both(stepper, model, h, segments):
    """Step the Python and the compiled path through ``segments`` of (steps, inputs); returns the steps taken."""
    k = model.constants
    x_py, s_py = model.state, list(model.get_state()["slip"])
    x_c, s_c = list(x_py), list(s_py)
    _assert_outputs_identical(equations.outputs(k, x_py, s_py, (0.0, 0.0, 0.0)),
                              stepper.outputs(x_c, s_c, (0.0, 0.0, 0.0)))
    taken = 0
    for n, inputs in segments:
        for _ in range(n):
            try:
                x_py, s_py = integrator.advance(k, x_py, s_py, inputs, h, COMM_STEP, model.omega_max)
            except DivergenceError as exc:
                with pytest.raises(DivergenceError) as compiled_exc:
                    stepper.advance(x_c, s_c, inputs, h, COMM_STEP, model.omega_max)
                assert str(compiled_exc.value) == str(exc)
                return taken
            x_c, s_c = stepper.advance(x_c, s_c, inputs, h, COMM_STEP, model.omega_max)
            taken += 1
            _assert_identical(x_py, x_c, f"states after {taken} steps")
            _assert_identical(s_py, s_c, f"slips after {taken} steps")
            _assert_outputs_identical(equations.outputs(k, x_py, s_py, inputs), stepper.outputs(x_c, s_c, inputs))
    if sys.version_info < (3, 12):
        assert _bits(equations.energy(k, x_py, s_py)) == _bits(stepper.energy(x_c, s_c))
    return taken


# --- random configurations and load profiles ---------------------------------------
def _in_range(name, value):
    SPECS[name].check(value)
    return value


def _scaled(name, low, high):
    """A value of parameter ``name`` log-uniform in [low, high] x its default (inside its documented range)."""
    default = SPECS[name].default
    return st.floats(math.log(low), math.log(high)).map(lambda e: _in_range(name, default * math.exp(e)))


def _maybe_zero(strategy):
    return st.one_of(st.just(0.0), strategy)


#: (drive.mode, worm.rigid, preloaded): every structure the layout and the preload distinguish.
STRUCTURES = [(1, False, True), (1, False, False), (0, False, False), (1, True, False), (0, True, False)]


@st.composite
def configurations(draw, mode, rigid, preloaded):
    preset = draw(st.sampled_from(["paper", "iso6336", "custom"]))
    p = {"drive.mode": mode, "worm.rigid": rigid, "preset": preset,
         "mesh.dampingInGap": draw(st.booleans()), "mesh.energyConsistent": draw(st.booleans()),
         "mesh.backlash": draw(_maybe_zero(st.floats(1e-6, 1e-4))),
         "worm.backlash": draw(_maybe_zero(st.floats(1e-6, 5e-5))),
         "mesh.dampingRatio": draw(st.floats(0.0, 0.3)),
         "mesh.stiffnessPhase": draw(st.floats(-math.pi, math.pi)),
         "table.inertia": draw(_scaled("table.inertia", 0.2, 3.0)),
         "worm.ratio": draw(st.floats(10.0, 80.0)),
         "worm.leadAngle": draw(st.floats(1.5 * DEG, 12 * DEG)),
         "worm.meshDampingRatio": draw(st.floats(0.0, 0.3)),
         "worm.axialDampingRatio": draw(st.floats(0.0, 0.5)),
         "worm.frictionDampingRatio": draw(st.floats(0.0, 1.0)),
         "worm.stribeckVelocity": draw(_scaled("worm.stribeckVelocity", 0.3, 3.0)),
         "motor.viscousDamping": draw(_maybe_zero(st.floats(0.0, 0.01))),
         "table.viscousDamping": draw(_maybe_zero(st.floats(0.0, 20.0))),
         "table.stribeckSpeed": draw(_scaled("table.stribeckSpeed", 0.3, 3.0)),
         "table.frictionDampingRatio": draw(st.floats(0.0, 1.0))}
    for n in (1, 2, 3):
        p[f"mesh.ste{n}.phase"] = draw(st.floats(-math.pi, math.pi))
    if preset == "custom":
        p["custom.meanStiffness"] = draw(_scaled("custom.meanStiffness", 0.2, 1.5))
        p["custom.stiffnessRatio"] = draw(st.floats(0.0, 0.6))
        for n in (1, 2, 3):  # STE harmonics zero or not
            p[f"custom.ste{n}.amplitude"] = draw(_maybe_zero(st.floats(1e-7, 5e-6)))
    # worm friction: off (mu_s = 0) or mu <= mu_s
    mu_s = draw(_maybe_zero(st.floats(0.01, 0.2)))
    p["worm.staticFrictionCoefficient"] = mu_s
    p["worm.frictionCoefficient"] = draw(st.floats(0.0, 1.0)) * mu_s
    # table friction: off (T_s = 0) or T_c <= T_s
    T_s = draw(_maybe_zero(st.floats(0.5, 40.0)))
    p["table.staticTorque"] = T_s
    p["table.coulombTorque"] = draw(st.floats(0.0, 1.0)) * T_s
    # preload (mode 1 with compliant worms only; a rigid double drive needs assemblyForce 0)
    p["preload.assemblyForce"] = draw(st.floats(50.0, 6000.0)) if preloaded else 0.0
    p["preload.stiffness"] = draw(st.floats(1e4, 1e7) if preloaded else _maybe_zero(st.floats(1e4, 1e7)))
    p["solver.internalStep"] = draw(st.sampled_from([0.0, 0.0, 4e-5, 2e-5]))
    return p


def _model(params):
    """The model at its preloaded assembly; a drawn internal step beyond RK4's stability limit
    (refused by the model) falls back to the automatic rule."""
    try:
        return DriveModel(params)
    except ValueError as exc:
        if "stability limit" not in str(exc):
            raise
        return DriveModel({**params, "solver.internalStep": 0.0})


_torque = st.one_of(st.just(0.0), st.floats(-20.0, 20.0))
_load = st.one_of(st.just(0.0), st.floats(-3000.0, 3000.0))
segments = st.lists(st.tuples(st.integers(1, 15), st.tuples(_torque, _torque, _load)), min_size=2, max_size=6)


@pytest.mark.parametrize("structure", STRUCTURES, ids=lambda s: "mode{}-{}-{}".format(
    s[0], "rigid" if s[1] else "compliant", "preloaded" if s[2] else "no_preload"))
@settings(max_examples=examples(40), deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_compiled_kernel_steps_bit_for_bit_like_the_python_model(kernel, structure, data):
    params = data.draw(configurations(*structure), label="params")
    profile = data.draw(segments, label="profile")
    unstable = data.draw(st.integers(0, 15), label="unstable")
    model = _model(params)
    assert (model.constants.F0 > 0.0) == structure[2]
    h = max(model.h, MIN_INTERNAL_STEP)
    if unstable == 0:  # now and then a step far beyond RK4's stability limit, to compare the divergence
        h = 3.0 * integrator.stable_step_limit(model.omega_max)
    _run_both(CompiledStepper(kernel, model.constants), model, h, profile)


#: State entries with full 53-bit mantissas (where libm pow(x, 2) and x * x can differ), and zero.
_state_entry = st.builds(lambda mantissa, exponent, sign: sign * math.ldexp(1.0 + mantissa / 2.0 ** 52, exponent),
                         st.integers(0, 2 ** 52 - 1), st.integers(-30, 10), st.sampled_from([-1.0, 1.0])) | st.just(0.0)


@settings(max_examples=examples(150), deadline=None, database=None)
@given(data=st.data())
def test_outputs_and_energy_agree_at_arbitrary_states(kernel, data):
    """Outputs and energy, squares (libm pow, as Python's x ** 2, not x * x) included, at states off any trajectory."""
    structure = data.draw(st.sampled_from(STRUCTURES), label="structure")
    model = _model(data.draw(configurations(*structure), label="params"))
    k = model.constants
    x = data.draw(st.lists(_state_entry, min_size=k.layout.n_states, max_size=k.layout.n_states), label="x")
    slip = data.draw(st.lists(_state_entry, min_size=1 + k.n_chains, max_size=1 + k.n_chains), label="slip")
    inputs = data.draw(st.tuples(_torque, _torque, _load), label="inputs")
    stepper = CompiledStepper(kernel, k)
    _assert_outputs_identical(equations.outputs(k, x, slip, inputs), stepper.outputs(x, slip, inputs))
    if sys.version_info < (3, 12):
        assert _bits(equations.energy(k, x, slip)) == _bits(stepper.energy(x, slip))


def test_squares_are_libm_pow_as_in_python(kernel):
    """x ** 2 in equations.energy is libm pow, which differs from x * x in the last bit for some x.

    At rest but for the table speed v, the energy of the rigid single drive is
    0.5 (I_t v ** 2): the kernel must match it for speeds where v ** 2 != v * v.
    """
    import random

    rng = random.Random(20240607)
    speeds = []
    while len(speeds) < 40:
        v = rng.uniform(0.5, 2.0)
        if v ** 2 != v * v:
            speeds.append(v)
    model = DriveModel({"drive.mode": 0, "worm.rigid": True, "preset": "paper"})
    stepper = CompiledStepper(kernel, model.constants)
    for v in speeds:
        x, slip = [0.0, v, 0.0, 0.0], [0.0, 0.0]
        assert _bits(stepper.energy(x, slip)) == _bits(equations.energy(model.constants, x, slip)), v


def test_default_double_drive_over_200_ms(kernel):
    """The default iso6336 double drive: 0.2 s of 1 ms steps through rest, drive, reversal and a load step."""
    model = DriveModel()
    profile = [(20, (0.0, 0.0, 0.0)), (40, (4.0, 3.0, 0.0)), (40, (4.0, 3.0, -1500.0)),
               (50, (-6.0, -2.0, 800.0)), (50, (0.0, 0.0, 0.0))]
    assert _run_both(CompiledStepper(kernel, model.constants), model, model.h, profile) == 200


@pytest.mark.parametrize("params", [{"preset": "paper"}, {"drive.mode": 0},
                                    {"worm.rigid": True, "preload.assemblyForce": 0.0}])
def test_divergence_is_reported_alike_and_the_state_kept(kernel, params):
    model = DriveModel(params)
    stepper = CompiledStepper(kernel, model.constants)
    h = 10 * integrator.stable_step_limit(model.omega_max)
    x, slip = model.state, model.get_state()["slip"]
    x_py, s_py, x_c, s_c = x, slip, x, slip
    for n in range(1, 50):
        try:
            x_py, s_py = integrator.advance(model.constants, x_py, s_py, (5.0, 5.0, 100.0), h, COMM_STEP,
                                            model.omega_max)
        except DivergenceError as exc:
            py_exc = exc
            break
        x_c, s_c = stepper.advance(x_c, s_c, (5.0, 5.0, 100.0), h, COMM_STEP, model.omega_max)
        _assert_identical(x_py, x_c, f"states after {n} steps")
    else:
        pytest.fail("the Python model did not diverge")
    before = (list(x_c), list(s_c))
    with pytest.raises(DivergenceError) as c_exc:
        stepper.advance(x_c, s_c, (5.0, 5.0, 100.0), h, COMM_STEP, model.omega_max)
    assert str(c_exc.value) == str(py_exc)
    # the arguments are unchanged, so the caller keeps the state before the failed step
    assert (x_c, s_c) == before


def _python_failure(model, x, slip, inputs, h):
    """How integrator.advance fails from ``x``: 1 if a step raises (math.cos(inf)), 3 if the bound check does."""
    n, hh = integrator.substeps(h, COMM_STEP)
    try:
        for _ in range(n):
            x, slip = integrator.step_once(model.constants, x, slip, inputs, hh)
    except ValueError:
        return 1
    assert not all(abs(v) <= integrator.DIVERGENCE_BOUND for v in x)
    return 3


@pytest.mark.parametrize("bad", [float("inf"), 1e300, float("nan"), 2e8])
def test_a_state_python_cannot_step_diverges_alike(kernel, bad):
    """Python's step raises (math.cos of an infinite angle) or its bound check fails: the kernel tells the same."""
    model = DriveModel()
    stepper = CompiledStepper(kernel, model.constants)
    x, slip = model.state, model.get_state()["slip"]
    x[0] = bad
    with pytest.raises(DivergenceError) as py_exc:
        integrator.advance(model.constants, x, slip, (0.0, 0.0, 0.0), model.h, COMM_STEP, model.omega_max)
    with pytest.raises(DivergenceError) as c_exc:
        stepper.advance(x, slip, (0.0, 0.0, 0.0), model.h, COMM_STEP, model.omega_max)
    assert str(c_exc.value) == str(py_exc.value)
    assert stepper.last_status == _python_failure(model, x, slip, (0.0, 0.0, 0.0), model.h)


@pytest.mark.parametrize("step", [0.0, -1e-3, float("nan"), float("inf")])
def test_a_bad_communication_step_is_the_same_value_error(kernel, step):
    model = DriveModel()
    stepper = CompiledStepper(kernel, model.constants)
    with pytest.raises(ValueError) as py_exc:
        integrator.advance(model.constants, model.state, model.get_state()["slip"], (0.0, 0.0, 0.0),
                           model.h, step, model.omega_max)
    with pytest.raises(ValueError) as c_exc:
        stepper.advance(model.state, model.get_state()["slip"], (0.0, 0.0, 0.0), model.h, step, model.omega_max)
    assert str(c_exc.value) == str(py_exc.value)


def test_each_physics_run_uses_the_kernel_it_names(physics_kernel):
    """conftest.py runs every physics test on both kernels; this one checks the switch itself."""
    assert DriveModel().kernel == physics_kernel
