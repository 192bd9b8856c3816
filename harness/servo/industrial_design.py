"""Design of the industrial servo with python-control, at the servo clock, on the full linearisation.

The plant is the drive's linearisation about its assembled rest state
(``double_worm_drive.linearisation``: every contact engaged), in two friction
states, *stuck* (the worm and bearing stick springs act) and *sliding* (they carry
a constant Coulomb force and add nothing).  Its 7 (double drive) or 4 (single)
coordinates keep the worm and pinion modes at 1.2-3 kHz that the two-mass model
leaves out, and the 125 us clock's Nyquist frequency (4 kHz) covers them.

The speed loop, broken at the torque command, is

    L_v(z) = C_PI(z) F(z) G_i(z) z^-1 D(z) P_m(z) F_v(z)

with C_PI the speed PI, F the current-set-point filters (PT2 low-pass and
band-stops), G_i the current loop's lag, z^-1 the clock of computation delay,
P_m the ZOH plant from the common torque to the mean motor angle / N, D the
difference quotient and F_v the actual-speed filter.  :func:`design` scans the
speed crossover (and the low-pass corner) for the largest bandwidth with
PM >= 45 deg and GM >= 6 dB in *both* friction states, then Kv for the largest
position-loop gain whose step response does not overshoot, then the
relative-angle loop on the differential mode of the same linearisation.  The
symmetrisation time is the speed loop's equivalent time constant (:func:`equivalent_time`).
"""
from __future__ import annotations

import math
from dataclasses import replace

import control as ct
import numpy as np
from double_worm_drive.constants import drive_constants
from double_worm_drive.control.feedforward import for_plant
from double_worm_drive.control.filters import band_stop, first_order_lowpass, lag_coefficient, second_order_lowpass
from double_worm_drive.control.industrial import MAX_STANDSTILL_WINDOW, ServoSettings
from double_worm_drive.linearisation import damping_matrix, stiffness_matrix
from double_worm_drive.model import DriveModel
from double_worm_drive.parameters import validate

from harness.servo.defaults import GM_MIN, IPO_CYCLES, PM_MIN, SERVO_CLOCK
from harness.servo.design import response_margins

#: Current loop's equivalent time constant [s]: two 62.5 us current-controller cycles.
CURRENT_TIME = 125e-6
#: Largest overshoot of the position loop's step response accepted for Kv [1].
MAX_OVERSHOOT = 0.01
#: Low-pass corners [Hz] the design tries (0: none).
LOWPASS_CANDIDATES = (0.0, 2000.0, 1000.0)


def linear_plant(params: dict, stuck: bool) -> tuple[ct.StateSpace, dict]:
    """Continuous linearisation: inputs (T_A, T_B) [N.m], outputs (phi_A, phi_B, table angle) [rad].

    Returns the state space and ``{"N", "J", "n_chains"}`` (total ratio, rigid inertia referred to the
    table per total motor torque [kg.m2], chains).
    """
    k = drive_constants(validate(params))
    if k.rigid:
        raise ValueError("the industrial servo needs the worm stage (worm.rigid = false)")
    lay = k.layout
    n = lay.n_coords
    m = np.diag(k.masses)
    kmat = np.array(stiffness_matrix(k, stuck))
    cmat = np.array(damping_matrix(k, stuck))
    minv = np.linalg.inv(m)
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ kmat, -minv @ cmat]])
    b = np.zeros((2 * n, 2))
    c = np.zeros((3, 2 * n))
    for i, chain in enumerate(lay.chains):
        b[n + chain.phi, i] = 1.0 / k.masses[chain.phi]
        c[i, chain.phi] = 1.0
    c[2, 0] = 1.0
    big_n = k.i_w * k.rho
    j = (k.n_chains * k.J_m * big_n ** 2 + k.I_t + k.n_chains * k.I_p * k.rho ** 2) / big_n
    return ct.ss(a, b, c, np.zeros((3, 2))), {"N": big_n, "J": j, "n_chains": k.n_chains}


def _modal_inputs(info: dict, mode: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Input mixing (2 x 1) and output rows for the common or differential mode."""
    big_n = info["N"]
    if info["n_chains"] == 1:
        mix = np.array([[1.0], [0.0]])
        motor = np.array([[1.0 / big_n, 0.0, 0.0]])
    elif mode == "common":
        mix = np.array([[0.5], [0.5]])
        motor = np.array([[0.5 / big_n, 0.5 / big_n, 0.0]])
    else:
        mix = np.array([[1.0], [-1.0]])
        motor = np.array([[1.0 / big_n, -1.0 / big_n, 0.0]])
    table = np.array([[0.0, 0.0, 1.0]])
    return mix, motor, table


def _response(sys: ct.StateSpace, z: np.ndarray) -> np.ndarray:
    """Frequency response of a discrete SISO state space at the points ``z`` (batched solve)."""
    a, b, c, d = (np.asarray(x) for x in (sys.A, sys.B, sys.C, sys.D))
    if a.shape[0] == 0:
        return np.full(z.shape, complex(d[0, 0]))
    mats = z[:, None, None] * np.eye(len(a)) - a
    x = np.linalg.solve(mats, np.broadcast_to(b, (len(z),) + b.shape))
    return (c @ x)[:, 0, 0] + d[0, 0]


def _biquad_response(coeffs, z: np.ndarray) -> np.ndarray:
    zi = 1.0 / z
    return (coeffs.b0 + coeffs.b1 * zi + coeffs.b2 * zi ** 2) / (1.0 + coeffs.a1 * zi + coeffs.a2 * zi ** 2)


class _Plant:
    """The discrete (ZOH) modal plants of one drive in one friction state, and their frequency responses."""

    def __init__(self, params: dict, stuck: bool, dt: float, mode: str, z: np.ndarray):
        cont, info = linear_plant(params, stuck)
        self.info = info
        mix, motor, table = _modal_inputs(info, mode)
        disc = ct.c2d(cont, dt, "zoh")
        a, b, c = np.asarray(disc.A), np.asarray(disc.B) @ mix, np.asarray(disc.C)
        self.motor = ct.ss(a, b, motor @ c, np.zeros((1, 1)), dt)
        self.table = ct.ss(a, b, table @ c, np.zeros((1, 1)), dt)
        self.motor_response = _response(self.motor, z)
        # modes at z = 1 the input cannot move (PBH rank test): the differential mode leaves the table's
        # rigid-body angle and speed alone
        n = a.shape[0]
        self.uncontrollable_at_one = n - int(np.linalg.matrix_rank(np.hstack([a - np.eye(n), b]), tol=1e-9))
        self.table_response = _response(self.table, z)


def _speed_loop(settings: ServoSettings, plant: _Plant, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(L_v, G_v): the speed loop broken at the torque, and the path torque command -> applied torque."""
    dt = settings.servo_clock
    zi = 1.0 / z
    pi = settings.speed_kp * (1.0 + (dt / settings.speed_tn) * zi / (1.0 - zi) if settings.speed_tn > 0 else 1.0)
    filt = (_biquad_response(second_order_lowpass(settings.lowpass_frequency, settings.lowpass_damping, dt), z)
            * _biquad_response(band_stop(settings.notch1_frequency, settings.notch1_width, settings.notch1_depth, dt), z)
            * _biquad_response(band_stop(settings.notch2_frequency, settings.notch2_width, settings.notch2_depth, dt), z))
    alpha = lag_coefficient(settings.current_time, dt)
    lag = alpha / (1.0 - (1.0 - alpha) * zi)
    actuator = filt * lag * zi
    speed_filter = _biquad_response(first_order_lowpass(settings.speed_filter_time, dt), z)
    d = (1.0 - zi) / dt
    return pi * actuator * d * plant.motor_response * speed_filter, actuator


def _frequencies(dt: float, points: int = 3000) -> np.ndarray:
    return np.logspace(0, math.log10(math.pi / dt) - 1e-3, points)


def _closed_speed(settings, plant, z):
    """Closed speed loop from the speed set point to the filtered actual speed, and L_v."""
    l_v, actuator = _speed_loop(settings, plant, z)
    return l_v / (1.0 + l_v), l_v, actuator


def speed_margins(settings: ServoSettings, plant: _Plant, w: np.ndarray) -> dict:
    """Margins, crossover and closed-loop bandwidth [rad/s] of the speed loop."""
    z = np.exp(1j * w * settings.servo_clock)
    t_v, l_v, _ = _closed_speed(settings, plant, z)
    out = response_margins(w, l_v)
    below = np.nonzero(np.abs(t_v) < 1.0 / math.sqrt(2.0))[0]
    out["bandwidth_rad_s"] = float(w[below[0]]) if len(below) else float("nan")
    return out


def _position_loop(settings: ServoSettings, plant: _Plant, z: np.ndarray, loop: int) -> np.ndarray:
    """Position loop broken at the position measurement, per unit Kv."""
    l_v, actuator = _speed_loop(settings, plant, z)
    dt = settings.servo_clock
    zi = 1.0 / z
    pi = settings.speed_kp * (1.0 + (dt / settings.speed_tn) * zi / (1.0 - zi) if settings.speed_tn > 0 else 1.0)
    sensor = plant.motor_response if loop == 0 else plant.table_response
    return pi * actuator * sensor / (1.0 + l_v)


def _stable_closed_loop(settings: ServoSettings, plant: _Plant, kv: float, loop: int) -> bool:
    """Closed-loop poles of the whole cascade inside the unit circle (python-control interconnection)."""
    sys = cascade_closed_loop(settings, plant, kv, loop)
    poles = np.linalg.eigvals(np.asarray(sys.A))
    # poles the loop cannot move stay at z = 1: the plant's uncontrollable ones, and with the speed loop
    # alone (kv = 0) the angle's integrator
    allowed = plant.uncontrollable_at_one + (0 if kv else 1)
    at_one = np.abs(poles - 1.0) < 1e-9
    if np.sum(at_one) > allowed:
        return False
    return bool(np.all(np.abs(poles[~at_one]) < 1.0))


def _gain_margin_holds(settings: ServoSettings, plant: _Plant, kv: float, loop: int, gm_min: float) -> bool:
    """The closed loop is stable as designed and with the loop's outer gain raised by ``gm_min`` [dB].

    The outer gain is Kv, or the speed PI's gain when ``kv`` is 0 (the speed loop alone).  Poles of the
    assembled loop, not a phase-crossing search: the lightly damped table mode (a collocated pole and zero
    pair seen from the motor) makes frequency-response phase crossings ambiguous.
    """
    factor = 10.0 ** (gm_min / 20.0)
    if not _stable_closed_loop(settings, plant, kv, loop):
        return False
    if kv:
        return _stable_closed_loop(settings, plant, kv * factor, loop)
    return _stable_closed_loop(replace(settings, speed_kp=settings.speed_kp * factor), plant, 0.0, loop)


def pole_gain_margin(settings: ServoSettings, plant: _Plant, kv: float, loop: int, top: float = 60.0) -> float:
    """Gain margin [dB] from the closed-loop poles: the largest rise of the outer gain (Kv, or the speed PI's
    gain when ``kv`` is 0) that keeps the loop stable, by bisection to 0.01 dB (``top``: inf above it)."""
    def stable(db):
        factor = 10.0 ** (db / 20.0)
        if kv:
            return _stable_closed_loop(settings, plant, kv * factor, loop)
        return _stable_closed_loop(replace(settings, speed_kp=settings.speed_kp * factor), plant, 0.0, loop)

    if not stable(0.0):
        return float("nan")
    if stable(top):
        return float("inf")
    low, high = 0.0, top
    while high - low > 0.01:
        mid = 0.5 * (low + high)
        low, high = (mid, high) if stable(mid) else (low, mid)
    return low


def _biquad_ss(coeffs, dt):
    a, b, c, d = coeffs.state_space()
    return ct.ss(np.array(a), np.array(b).reshape(2, 1), np.array(c).reshape(1, 2), np.array([[d]]), dt)


def cascade_closed_loop(settings: ServoSettings, plant: _Plant, kv: float, loop: int,
                        speed_input: bool = False) -> ct.StateSpace:
    """Discrete closed loop, position set point -> measured position, assembled from python-control pieces.

    ``speed_input``: the loop from the speed set point instead, to [motor angle / N, measured position].
    """
    dt = settings.servo_clock
    s = settings
    filters = [_biquad_ss(second_order_lowpass(s.lowpass_frequency, s.lowpass_damping, dt), dt),
               _biquad_ss(band_stop(s.notch1_frequency, s.notch1_width, s.notch1_depth, dt), dt),
               _biquad_ss(band_stop(s.notch2_frequency, s.notch2_width, s.notch2_depth, dt), dt)]
    alpha = lag_coefficient(s.current_time, dt)
    lag = ct.ss([[1.0 - alpha]], [[1.0]], [[alpha * (1.0 - alpha)]], [[alpha]], dt)
    delay = ct.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]], dt)
    ki = s.speed_kp * dt / s.speed_tn if s.speed_tn > 0 else 0.0
    pi = ct.ss([[1.0]], [[ki]], [[1.0]], [[s.speed_kp]], dt) if ki else ct.ss([], [], [], [[s.speed_kp]], dt)
    actuator = pi
    for f in filters + [lag, delay]:
        actuator = ct.series(actuator, f)
    sensor = plant.motor if loop == 0 else plant.table
    both = ct.ss(plant.motor.A, plant.motor.B, np.vstack([np.asarray(plant.motor.C), np.asarray(sensor.C)]),
                 np.zeros((2, 1)), dt)
    diff = ct.ss([[0.0]], [[1.0]], [[-1.0 / dt]], [[1.0 / dt]], dt)
    speed_filter = _biquad_ss(first_order_lowpass(s.speed_filter_time, dt), dt)
    speed_sensor = ct.series(diff, speed_filter)
    # error e_v = kv (r - y_pos) - v_meas;  feedback from [motor, position] outputs
    fb = ct.append(speed_sensor, ct.ss([], [], [], [[kv]], dt))
    fb = ct.series(fb, ct.ss([], [], [], [[1.0, 1.0]], dt))
    forward = ct.series(actuator, both)
    closed = ct.feedback(forward, fb)  # speed set point -> [motor angle / N, measured position]
    if speed_input:
        return closed
    return ct.series(ct.ss([], [], [], [[kv]], dt), closed, ct.ss([], [], [], [[0.0, 1.0]], dt))


def _meets(pm_min: float, gm_min: float):
    """The phase-margin rule PM >= pm_min from the frequency response at the gain crossover.

    A loop whose gain never crosses 1 from above (the stuck drive's speed loop: a stiff spring seen
    through a differentiator) has no phase margin to keep.  The gain margin is checked on the
    closed-loop poles (:func:`_gain_margin_holds`), not here.
    """
    def meets(m: dict) -> bool:
        pm = m["phase_margin_deg"]
        return math.isnan(pm) or pm >= pm_min
    return meets


def equivalent_time(settings: ServoSettings, plant: _Plant) -> float:
    """The speed loop's equivalent time constant [s]: when its speed step response first reaches 1 - 1/e.

    The time a first-order lag with the same rise would take; the position set point is symmetrised
    with it, so that the 100 % speed feed-forward and the position loop agree during a move.
    """
    dt = settings.servo_clock
    closed = cascade_closed_loop(settings, plant, 0.0, 0, speed_input=True)
    angle = np.asarray(ct.step_response(closed, T=np.arange(0, 0.1, dt)).outputs)[0].reshape(-1)
    speed = np.diff(angle) / dt
    return float((np.argmax(speed >= 1.0 - math.exp(-1.0)) + 1) * dt)


def design(params: dict, loop: str, servo_clock: float = SERVO_CLOCK, ipo_cycles: int = IPO_CYCLES,
           torque_limit: float = 20.0, pm_min: float = PM_MIN, gm_min: float = GM_MIN) -> dict:
    """Industrial servo settings for the plant ``params`` and ``loop`` ("semi" or "full"), with their margins.

    Returns ``{"settings": ServoSettings, "speed_margins": {stuck, sliding}, "position_margins": ...,
    "relative_margins": ..., "symmetrisation_time_s", "designs_evaluated"}``.
    """
    loop_index = {"semi": 0, "full": 1}[loop]
    dt = servo_clock
    w = _frequencies(dt)
    z = np.exp(1j * w * dt)
    plants = {state: _Plant(params, state == "stuck", dt, "common", z) for state in ("stuck", "sliding")}
    info = plants["stuck"].info
    big_n, j, chains = info["N"], info["J"], info["n_chains"]
    model = DriveModel(params)
    ff = for_plant(model.constants, model.outputs()["wormA.force"])
    base = ServoSettings(servo_clock=dt, ipo_cycles=ipo_cycles, loop=loop_index, motors=chains, total_ratio=big_n,
                         current_time=CURRENT_TIME, speed_filter_time=dt, feedforward=ff, torque_limit_a=torque_limit,
                         torque_limit_b=torque_limit,
                         standstill_window=0.5 * MAX_STANDSTILL_WINDOW, kv=0.0, speed_kp=0.0)
    meets = _meets(pm_min, gm_min)
    best, evaluated = _scan_speed_pi(base, plants, w, j, pm_min, gm_min,
                                     [{"lowpass_frequency": lowpass} for lowpass in LOWPASS_CANDIDATES
                                      if lowpass < 0.5 / dt])  # a corner must lie below the Nyquist frequency
    if best is None:
        raise ValueError("no speed PI of the family meets the margins in both friction states")
    speed_settings, speed_m, speed_bw = best
    # symmetrisation: the speed loop's equivalent time, one whole clock (the computation delay) plus a PT1
    tau = equivalent_time(speed_settings, plants["sliding"])
    speed_settings = replace(speed_settings, symmetrisation_delay=1, symmetrisation_time=max(0.0, tau - dt))
    # position loop: the largest Kv without overshoot, margins in both states
    best_kv = None
    for kv in np.logspace(0, math.log10(0.5 * speed_bw), 30):
        ok = True
        pos_m = {}
        for state, p in plants.items():
            l_p = float(kv) * _position_loop(speed_settings, p, z, loop_index)
            pos_m[state] = response_margins(w, l_p)
            if not meets(pos_m[state]):
                ok = False
        evaluated += 1
        if not ok or not all(_gain_margin_holds(speed_settings, p, float(kv), loop_index, gm_min)
                             for p in plants.values()):
            continue
        closed = cascade_closed_loop(speed_settings, plants["sliding"], float(kv), loop_index)
        resp = ct.step_response(closed, T=np.arange(0, 0.3, dt))
        y = np.asarray(resp.outputs).reshape(-1)
        if y.max() > 1.0 + MAX_OVERSHOOT:
            continue
        best_kv = (float(kv), pos_m)
    if best_kv is None:
        raise ValueError("no position gain Kv meets the margins without overshoot")
    settings = replace(speed_settings, kv=best_kv[0])
    for state, p in plants.items():  # report the gain margins of the poles (the response's are ambiguous here)
        speed_m[state]["gain_margin_dB"] = pole_gain_margin(speed_settings, p, 0.0, loop_index)
        best_kv[1][state]["gain_margin_dB"] = pole_gain_margin(settings, p, settings.kv, loop_index)
    relative = None
    if chains == 2:
        settings, relative = _design_relative(params, settings, w, pm_min, gm_min)
    return {"settings": settings, "speed_margins": speed_m, "speed_bandwidth_rad_s": speed_bw,
            "position_margins": best_kv[1], "relative_margins": relative,
            "symmetrisation_time_s": tau, "designs_evaluated": evaluated}


def _design_relative(params, settings: ServoSettings, w, pm_min, gm_min):
    """Relative-angle loop: the speed-loop family on the differential mode, then its own P gain."""
    dt = settings.servo_clock
    z = np.exp(1j * w * dt)
    plants = {state: _Plant(params, state == "stuck", dt, "differential", z) for state in ("stuck", "sliding")}
    j_diff = 2.0 * DriveModel(params, assemble=False).constants.J_m * settings.total_ratio  # per motor torque

    meets = _meets(pm_min, gm_min)
    # the differential torque bypasses the current-set-point filters (industrial.IndustrialServo.step)
    best, _ = _scan_speed_pi(settings, plants, w, j_diff, pm_min, gm_min,
                             [{"lowpass_frequency": 0.0, "notch1_frequency": 0.0, "notch2_frequency": 0.0}])
    if best is None:
        raise ValueError("no relative-angle loop meets the margins in both friction states")
    trial, margins, bw = best
    kv_rel = None
    for kv in np.logspace(0, math.log10(0.5 * bw), 20):
        if all(meets(response_margins(w, float(kv) * _position_loop(trial, p, z, 0))) for p in plants.values()) \
                and all(_gain_margin_holds(trial, p, float(kv), 0, gm_min) for p in plants.values()):
            kv_rel = float(kv)
    out = replace(settings, relative_kp=trial.speed_kp, relative_tn=trial.speed_tn, relative_kv=kv_rel or 0.0)
    for state, p in plants.items():
        margins[state]["gain_margin_dB"] = pole_gain_margin(trial, p, 0.0, 0)
    return out, {"speed": margins, "kv": kv_rel, "bandwidth_rad_s": bw}


def _scan_speed_pi(base: ServoSettings, plants: dict, w: np.ndarray, inertia: float, pm_min: float,
                   gm_min: float, variants: list[dict]):
    """The largest sliding-state crossover of the PI family Kp = w_c J, Tn = 4 / w_c over ``variants`` (setting
    overrides, e.g. low-pass corners) that meets the margins in every friction state of ``plants``.

    ``inertia`` J [kg.m2 per N.m of the loop's torque]; returns ``((settings, margins, crossover) or None,
    designs evaluated)``.
    """
    meets = _meets(pm_min, gm_min)
    dt = base.servo_clock
    best, evaluated = None, 0
    for overrides in variants:
        for wc in np.logspace(math.log10(50.0), math.log10(0.25 * math.pi / dt), 24):
            trial = replace(base, speed_kp=float(wc * inertia), speed_tn=float(4.0 / wc), **overrides)
            margins = {state: speed_margins(trial, p, w) for state, p in plants.items()}
            evaluated += 1
            if all(meets(m) for m in margins.values()) and all(
                    _gain_margin_holds(trial, p, 0.0, 0, gm_min) for p in plants.values()):
                crossover = margins["sliding"]["crossover_rad_s"]
                if best is None or crossover > best[2]:
                    best = (trial, margins, crossover)
    return best, evaluated
