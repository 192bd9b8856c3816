"""Claim: the industrial servo's C twin steps bit for bit like its Python specification.

The reference is the specification itself (``double_worm_drive.control.industrial``), not a number:
random settings (clocks, IPO and jerk cycles, one or two motors, both loops, filters and notches,
feed-forward, quadrant and backlash compensation, limits that saturate) and random measured angles
and set points drive both, and every torque must be identical to the last bit (compared by IEEE
encoding).  The compiled loop around a plant FMU (``run_compiled``) must give the record of the
reference path (``loop._run_industrial``: fmpy and the Python servo) bit for bit.
"""
from __future__ import annotations

import ctypes
import math
import struct

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from double_worm_drive.control.feedforward import FeedForward
from double_worm_drive.control.industrial import IndustrialServo, ServoSettings
from harness.servo.compiled_servo import CompiledServo, SettingsStruct, layout


def _bits(x: float) -> bytes:
    return struct.pack("<d", x)


def test_the_ctypes_layout_matches_the_c_structs():
    size, _, offset = layout()
    assert size == ctypes.sizeof(SettingsStruct)
    assert offset == SettingsStruct.feedforward.offset


@st.composite
def servo_settings(draw):
    clock = draw(st.sampled_from([62.5e-6, 125e-6, 250e-6, 500e-6]))
    nyquist = 0.5 / clock
    motors = draw(st.sampled_from([1, 2]))
    ff = FeedForward(n_chains=motors, total_ratio=240.0, motor_inertia=1.5e-3, motor_damping=draw(st.floats(0, 1e-3)),
                     load_inertia=draw(st.floats(1.0, 100.0)), bearing_coulomb=draw(st.floats(0, 6.0)),
                     bearing_static=draw(st.floats(0, 8.0)), bearing_stribeck=1e-3, bearing_viscous=2.0,
                     lead=0.0015, pitch_radius=0.0286, sliding_ratio=0.0285, friction=draw(st.floats(0, 0.1)),
                     static_friction=draw(st.floats(0, 0.12)), stribeck_velocity=0.01,
                     preload_force=draw(st.floats(0, 3000.0)) if motors == 2 else 0.0)
    freq = st.one_of(st.just(0.0), st.floats(0.05 * nyquist, 0.9 * nyquist))
    return ServoSettings(
        servo_clock=clock, ipo_cycles=draw(st.integers(1, 16)), jerk_cycles=draw(st.integers(1, 12)),
        loop=draw(st.sampled_from([0, 1])), motors=motors, total_ratio=240.0,
        motor_counts=draw(st.sampled_from([2 ** 16, 2 ** 20])), table_counts=draw(st.sampled_from([2 ** 20, 2 ** 26])),
        kv=draw(st.floats(0, 200.0)), speed_kp=draw(st.floats(0, 2000.0)), speed_tn=draw(st.floats(0, 0.05)),
        speed_filter_time=draw(st.sampled_from([0.0, clock, 2 * clock])), lowpass_frequency=draw(freq),
        lowpass_damping=draw(st.floats(0.1, 1.5)), notch1_frequency=draw(freq), notch1_width=draw(st.floats(0.05, 1.0)),
        notch1_depth=draw(st.floats(0.0, 1.0)), notch2_frequency=draw(freq), current_time=draw(st.sampled_from([0.0, clock])),
        symmetrisation_time=draw(st.sampled_from([0.0, 2 * clock, 7 * clock])),
        symmetrisation_delay=draw(st.integers(0, 3)), speed_feedforward=draw(st.sampled_from([0.0, 1.0])),
        feedforward=ff, qec_amplitude=draw(st.floats(0, 0.05)), qec_time=draw(st.sampled_from([0.0, 1e-3, 5e-3])),
        relative_kv=draw(st.floats(0, 1000.0)), relative_kp=draw(st.floats(0, 500.0)),
        relative_tn=draw(st.floats(0, 0.02)), tension_torque=draw(st.sampled_from([0.0, 0.7, 3.0])),
        torque_limit_a=draw(st.floats(0.5, 20.0)),
        torque_limit_b=draw(st.floats(0.5, 20.0)),
        standstill_window=draw(st.floats(0, 2e-7)), backlash_compensation=draw(st.floats(0, 1e-4)),
        backlash_ramp_time=draw(st.floats(1e-3, 2e-2)))


@given(s=servo_settings(), seed=st.integers(0, 2 ** 32 - 1))
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_compiled_servo_equals_the_specification_bit_for_bit(s, seed):
    python, compiled = IndustrialServo(s), CompiledServo(s)
    rng = np.random.default_rng(seed)
    angle = speed = 0.0
    motor_a = motor_b = table = 0.0
    for k in range(400):
        if k % 40 == 0:
            speed = float(rng.choice([0.0, 0.05, -0.05, 1.0, -2.0]))
        angle += speed * s.servo_clock
        motor_a += float(rng.normal(0, 1e-3)) + 240.0 * speed * s.servo_clock
        motor_b = motor_a + float(rng.normal(0, 1e-5))
        table = motor_a / 240.0 + float(rng.normal(0, 1e-6))
        a = python.step(angle, speed, motor_a, motor_b, table)
        b = compiled.step(angle, speed, motor_a, motor_b, table)
        assert [_bits(x) for x in a] == [_bits(x) for x in b], f"clock {k}: {a} != {b}"


@pytest.fixture(scope="module")
def native_plant(tmp_path_factory):
    from harness.cosim.native_plant import build_native_plant

    return build_native_plant(tmp_path_factory.mktemp("native"))


@pytest.mark.parametrize("drive, loop", [("double", "semi"), ("single-b20", "full")])
def test_compiled_loop_gives_the_reference_paths_record_bit_for_bit(native_plant, drive, loop):
    from harness.cosim.master import Master
    from harness.servo.compiled_servo import run_compiled
    from harness.servo.drives import make_config
    from harness.servo.loop import _run_industrial
    from harness.servo.references import sine_reference

    config = make_config(drive, loop)
    ref = sine_reference(math.radians(0.2), 2.0, ramp=0.25)

    def load(t):
        return 80.0 * math.sin(9.0 * t)

    with Master(native_plant) as master:
        reference = _run_industrial(master, config, ref, 0.5, load, None)
        compiled = run_compiled(master, config, ref, 0.5, load, None)
        # and without a load torque (the experiments' case: the compiled loop then leaves its loads at zero)
        reference_unloaded = _run_industrial(master, config, ref, 0.25, None, None)
        compiled_unloaded = run_compiled(master, config, ref, 0.25, None, None)
    for reference, compiled in ((reference, compiled), (reference_unloaded, compiled_unloaded)):
        assert set(reference.dtype.names) == set(compiled.dtype.names)
        for name in reference.dtype.names:
            assert np.array_equal(reference[name].view(np.uint64), compiled[name].astype(float).view(np.uint64)), name
        assert np.ptp(reference["table.angle"]) > 1e-4  # the table moved


def test_without_a_c_compiler_the_loop_steps_the_python_specification(native_plant, monkeypatch, capsys):
    from harness.cosim.master import Master
    from harness.servo import compiled_servo
    from harness.servo.drives import make_config
    from harness.servo.loop import _run_industrial, run_loop

    def no_compiler():
        raise compiled_servo.CompilerMissing("C compiler 'cc' not found (set $CC)")

    monkeypatch.setattr(compiled_servo, "library", no_compiler)
    config = make_config("single-b5", "semi")
    with Master(native_plant) as master:
        fallback = run_loop(master, config, lambda t: (1e-4, 0.0), 0.05)
        reference = _run_industrial(master, config, lambda t: (1e-4, 0.0), 0.05, None, None)
    assert "steps in Python" in capsys.readouterr().err
    assert np.array_equal(fallback["table.angle"], reference["table.angle"])
