"""Encoders, torque-distribution laws, linear design and reference profiles (harness/)."""
import math

import control as ct
import numpy as np
import pytest

from harness.servo.controllers import PIDGains
from harness.servo.design import TwoMass, design, margins, two_mass_model
from harness.servo.laws import DirectionSplit, ElectricalBias, SingleMotor
from harness.servo.encoders import quantize
from harness.servo.references import move_profile, sequence


def test_quantize_to_the_nearest_count():
    inc = 2 * math.pi / 1000
    assert quantize(0.0, 1000) == 0.0
    assert quantize(0.49 * inc, 1000) == 0.0 and quantize(0.51 * inc, 1000) == pytest.approx(inc)
    assert quantize(-0.51 * inc, 1000) == pytest.approx(-inc)
    for a in np.linspace(-3, 3, 101):
        assert abs(quantize(a, 2 ** 20) - a) <= math.pi / 2 ** 20
    with pytest.raises(ValueError):
        quantize(1.0, 0)


def _stepped_law(law):
    """The specification's Law that the FMU parameters of the harness law ``law`` build (the one mapping)."""
    from double_worm_drive.controller_axis import BaselineAxis
    from double_worm_drive.controller_interface import defaults

    from harness.servo.fmu_parameters import law_parameters
    from harness.servo.loop import LoopConfig

    config = LoopConfig(gains=PIDGains(1.0), law=law)
    values = {**defaults(), **law_parameters(law, config)}
    return BaselineAxis(values).law


def test_distribution_laws():
    assert _stepped_law(SingleMotor()).update(3.0, 0.0, 0.0, 0.0) == (3.0, 0.0)
    split = _stepped_law(DirectionSplit(hold_torque=1.0, drag_torque=0.5))
    assert split.update(2.0, 1, 0.0, 0.0) == (3.5, -0.5)
    assert split.update(-2.0, -1, 0.0, 0.0) == (0.5, -3.5)
    assert split.update(0.0, 0, 0.0, 0.0) == (1.0, -1.0)
    ta, tb = _stepped_law(ElectricalBias(1.0)).update(0.6, 0, 0.0, 0.0)
    assert ta + tb == pytest.approx(0.6) and ta - tb == pytest.approx(2.0)
    fading = _stepped_law(ElectricalBias(1.0, fade_torque=4.0))
    for u, bias in ((0.0, 1.0), (2.0, 0.5), (5.0, 0.0)):
        ta, tb = fading.update(u, 0, 0.0, 0.0)
        assert ta - tb == pytest.approx(2 * bias)


def test_every_law_and_controller_has_a_row_in_the_one_table():
    from harness.servo import laws
    from harness.servo.defaults import CONTROLLERS
    from harness.servo.fmu_parameters import CONTROLLER_PARAMETERS, LAW_PARAMETERS

    law_types = {obj for obj in vars(laws).values() if isinstance(obj, type) and obj.__module__ == laws.__name__}
    assert law_types == set(LAW_PARAMETERS)
    assert set(CONTROLLERS) == set(CONTROLLER_PARAMETERS) | {"industrial"}
    assert sorted(kind for kind, _ in LAW_PARAMETERS.values()) == [0, 1, 2, 3]


def test_direction_split_torques_from_worm_mechanics():
    """T_hold = P a (holds the preload against back-driving); drag = mu P r_w / cos(a_n)."""
    params = {"worm.leadAngle": math.radians(3), "worm.wheelRadius": 0.045, "worm.ratio": 30.0,
              "worm.frictionCoefficient": 0.06, "worm.normalPressureAngle": math.radians(20)}
    law = DirectionSplit.for_plant(params, 1000.0)
    a = 0.045 / 30.0
    assert law.hold_torque == pytest.approx(1000.0 * a)
    assert law.drag_torque == pytest.approx(0.06 * 1000.0 * (a / math.tan(math.radians(3))) / math.cos(math.radians(20)))


def test_two_mass_plant_has_the_rigid_body_gain_and_resonance():
    m = TwoMass(J1=2.0, J2=3.0, K=600.0, c=0.0, N=10.0)
    p = m.plant("full")
    poles = np.sort(np.abs(ct.poles(p)))
    assert poles[:2] == pytest.approx([0, 0], abs=1e-6)
    assert poles[-1] == pytest.approx(math.sqrt(600 * 5 / 6), rel=1e-9)
    # low frequency: theta = N u / ((J1 + J2) s^2)
    s = 1e-3j
    assert abs(p(s) * s ** 2 * 5.0 / 10.0) == pytest.approx(1.0, rel=1e-6)


def test_drive_stiffness_of_the_two_mass_model_matches_a_static_table_load():
    """K is the table-load stiffness with motors held and friction sliding: check it on the pure model."""
    from double_worm_drive.model import DriveModel
    params = {"drive.mode": 0, "worm.frictionCoefficient": 0.0, "worm.staticFrictionCoefficient": 0.0,
              "table.coulombTorque": 0.0, "table.staticTorque": 0.0, "mesh.backlash": 0.0,
              "preset": "custom", "custom.stiffnessRatio": 0.0, "custom.ste1.amplitude": 0.0,
              "custom.ste2.amplitude": 0.0, "custom.ste3.amplitude": 0.0}
    k = two_mass_model(params).K
    model = DriveModel(params)
    kmat = np.array(model.stiffness_matrix())
    # hold the motor (phi) by removing its row/column; unit torque on the table
    keep = [0, 2, 3]
    theta = np.linalg.solve(kmat[np.ix_(keep, keep)], [1.0, 0.0, 0.0])
    assert k == pytest.approx(1.0 / theta[0], rel=1e-12)
    # independent series-spring estimate: gear mesh, worm mesh and axial support in series at the table
    r1, r2, rwh = model.constants.r1, model.constants.r2, model.constants.r_wh
    compliance = 1 / (model.constants.k_m * r2 ** 2) + (r1 / (r2 * rwh)) ** 2 * (1 / model.constants.k_w + 1 / model.constants.k_ax)
    assert k == pytest.approx(1.0 / compliance, rel=1e-9)


def test_margins_agree_with_python_control_on_a_simple_loop():
    m = TwoMass(J1=1e-6, J2=1.0, K=1e9, c=1.0, N=1.0)  # nearly rigid: 1/s^2
    gains = PIDGains(kp=100.0, kd=20.0, tf=1e-3)
    ours = margins(m, gains, 1e-3, "full")
    loop = ct.c2d(gains.transfer_function(), 1e-3, "tustin") * ct.c2d(m.plant("full"), 1e-3, "zoh")
    _, pm, _, wcp = ct.margin(loop)
    assert ours["phase_margin_deg"] == pytest.approx(pm, abs=0.2)
    assert ours["crossover_rad_s"] == pytest.approx(wcp, rel=2e-3)
    assert ours["stable"]


def test_cascade_margins_agree_with_python_control_transfer_functions():
    """At 1 ms the z-polynomials are still accurate: python-control's margin() on the same loops."""
    from harness.servo.controllers import CascadeGains
    from harness.servo.design import cascade_margins

    m = two_mass_model({"drive.mode": 0})
    gains = CascadeGains(kv=50.0, kp_v=100.0, ki_v=2500.0)
    dt = 1e-3
    z = ct.tf([1, 0], [1], dt)
    c_v = ct.c2d(gains.velocity_pi.transfer_function(), dt, "tustin")
    p_semi = ct.c2d(m.plant("semi"), dt, "zoh")
    g_v = ct.minreal((z - 1) / (dt * z) * p_semi, verbose=False)
    inner_tf = c_v * g_v
    outer_tf = gains.kv * ct.c2d(m.plant("full"), dt, "zoh") * ct.feedback(c_v, g_v)
    inner, outer = cascade_margins(m, gains, dt, "full")
    for ours, tf in ((inner, inner_tf), (outer, outer_tf)):
        _, pm, _, wcp = ct.margin(tf)
        assert ours["phase_margin_deg"] == pytest.approx(pm, abs=0.5)
        assert ours["crossover_rad_s"] == pytest.approx(wcp, rel=5e-3)
    assert outer["stable"] and inner["stable"]
    # the closed loop the stability check uses is the python-control feedback of the same loop
    t = np.arange(0, 0.2, dt)
    from harness.servo.design import cascade_closed_loop
    ours_step = ct.step_response(cascade_closed_loop(m, gains, dt, "full"), T=t).outputs[1, 0]
    ref_step = ct.step_response(ct.feedback(outer_tf, 1), T=t).outputs
    np.testing.assert_allclose(ours_step, ref_step, atol=1e-5)  # the z-polynomials lose ~1e-6 here


def test_design_meets_the_margins_it_promises():
    d = design({"drive.mode": 1}, "full")
    assert d["margins"]["phase_margin_deg"] >= 45 and d["margins"]["gain_margin_dB"] >= 6
    assert d["margins"]["stable"]


def test_move_profiles_reach_their_targets():
    prof = move_profile(0.0, 1.0, 0.5, v_max=2.0, a_max=10.0)
    assert prof(0.0) == (0.0, 0.0) and prof(0.5 + prof.duration + 1e-9) == (1.0, 0.0)
    assert prof(0.5 + prof.duration / 2)[0] == pytest.approx(0.5)
    ref, reads = sequence([(0.2, 0.1), (-0.1, 0.2, 0.5, 5.0)], 0.0, 1.0, 10.0)
    assert ref(reads[0])[0] == pytest.approx(0.2) and ref(reads[1])[0] == pytest.approx(-0.1)


def test_a_sequence_picks_the_move_a_scan_of_the_moves_picks():
    moves = [(0.01 * ((-1) ** i) * (i % 7), 0.05 * (i % 3)) for i in range(200)]  # zero holds and repeats
    ref, reads = sequence(moves, 0.0, 0.5, 5.0)
    # the moves as sequence() chains them, and the last begun by t found by a scan (its definition)
    segments, t0, pos = [], 0.0, 0.0
    for target, hold in moves:
        prof = move_profile(pos, target, t0, 0.5, 5.0)
        segments.append((t0, prof))
        t0 += prof.duration + hold  # as sequence() adds: t0 + (duration + hold)
        pos = target

    def scanned(time):
        for start, prof in reversed(segments):
            if time >= start:
                return prof(time)
        return 0.0, 0.0

    times = np.concatenate([np.linspace(-0.1, reads[-1] + 0.1, 20011), [s for s, _ in segments], reads])
    for time in times:
        assert ref(float(time)) == scanned(float(time))
    assert ref(math.nan) == (0.0, 0.0)
