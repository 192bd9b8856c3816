"""The industrial servo axis of a CNC rotary table, one servo clock at a time.

Modelled on a CNC with digital drives (SINUMERIK 840D sl with SINAMICS S120: the
position loop in the drive at the speed-controller clock, DSC; friction and
quadrant-error compensation after function manual K3 section 5.6; backlash
compensation after machine datum MD32450).  Per servo clock T_s:

1. **Interpolator (IPO).** Every ``ipo_cycles`` clocks the IPO set point
   (angle, speed) is sampled and passed through a moving-average jerk filter of
   ``jerk_cycles`` IPO periods.  The fine interpolator joins the last two
   filtered IPO points by a cubic Hermite segment, so its angle, speed and
   acceleration set points lag the IPO by one IPO period.
2. **Feed-forward.** 100 % speed feed-forward (``speed_feedforward``) and the
   torque feed-forward of the drive's inverse model
   (:func:`.feedforward.motor_torques`: inertia and friction of every chain,
   with the worm efficiencies by power-flow direction).  The position set point
   of the position loop is *symmetrised*: delayed by ``symmetrisation_delay``
   whole clocks and a first-order lag ``symmetrisation_time``, the speed loop's
   equivalent time constant, so that the feed-forward does not overshoot.
3. **Position loop:** v_set = Kv (theta_sym - theta_meas) + v_ff + v_qec, on the
   mean motor encoder / N (semi-closed) or the table encoder (fully closed).
4. **Quadrant-error compensation:** at each sign change of the set-point speed
   (also after a dwell) an injection ``qec_amplitude`` (in the new direction) is
   added to the speed set point and decays with ``qec_time``.
5. **Speed loop:** PI (Kp, Tn) on the mean motor speed referred to the table:
   the difference quotient of the quantised motor angles, through a first-order
   actual-value filter.  Inside the standstill window (set point at rest and
   |position error| < ``standstill_window``) the integrator holds.
6. **Current set point:** the speed PI's torque through a PT2 low-pass and two
   band-stops (:mod:`.filters`), then the torque feed-forward added per motor.
7. **Two motors on one load:** the speed PI acts on the common mode (half to each
   motor); a relative-angle loop (P on (phi_A - phi_B)/N, PI on its rate) holds
   the worms' relative position.  An electrical tension ``tension_torque`` (840D TE3,
   an option) adds +T to motor A and -T to motor B.  Per-motor saturation gives the relative loop
   and the feed-forward priority; the speed PI gets the common headroom that is
   left, and its integrator stops when that clips (conditional integration).
8. **Current loop:** each motor torque follows its command through a first-order
   lag ``current_time`` (an ideal torque source behind the current loop's
   equivalent time constant).

The host applies the torques one clock later (one clock of computation delay).
Pure standard library; the C twin (``c/industrial_servo.c``) follows it line for line.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

from ..controller import quantize
from .feedforward import FeedForward, motor_torques
from .schema import setting, units
from .filters import BiquadState, band_stop, first_order_lowpass, lag_coefficient, second_order_lowpass

#: Longest IPO period, jerk filter and symmetrisation delay [clocks] (the C twin's buffers).
SERVO_MAX_CYCLES = 64
#: Largest standstill window [rad]: 0.05 arcsec, a floor on the reversal value B.
MAX_STANDSTILL_WINDOW = 0.05 * math.pi / (180.0 * 3600.0)


@dataclass(frozen=True)
class ServoSettings:
    """Settings of the industrial servo (SI; speeds and angles referred to the table, torques per motor)."""

    servo_clock: float = setting(125e-6, 's', 'T_s, position and speed loop clock')
    ipo_cycles: int = setting(8, '1', 'servo clocks per IPO period (IPO period = ipo_cycles T_s)')
    jerk_cycles: int = setting(8, '1', 'IPO periods of the moving-average jerk filter (1: none)')
    loop: int = setting(0, '1', '0 semi-closed (motor encoders), 1 fully closed (table encoder)')
    motors: int = setting(2, '1', 'motors on the table: 1 (conventional drive) or 2 (double drive)')
    total_ratio: float = setting(240.0, '1', 'N, motor angle per table angle')
    motor_counts: int = setting(2 ** 20, '1', 'motor encoder counts per revolution')
    table_counts: int = setting(2 ** 26, '1', 'table encoder counts per revolution')
    kv: float = setting(50.0, '1/s', 'position-loop gain Kv')
    speed_kp: float = setting(0.0, 'N.m.s/rad', 'speed PI gain: total torque per table speed error')
    speed_tn: float = setting(0.01, 's', 'speed PI integral time Tn (0: P only)')
    speed_filter_time: float = setting(0.0, 's', 'actual-speed PT1 filter (0: none)')
    lowpass_frequency: float = setting(0.0, 'Hz', 'PT2 current-set-point low-pass (0: none)')
    lowpass_damping: float = setting(0.7, '1', 'damping of the PT2 low-pass')
    notch1_frequency: float = setting(0.0, 'Hz', 'band-stop 1 (0: none)')
    notch1_width: float = setting(0.3, '1', 'pole damping (width) of band-stop 1')
    notch1_depth: float = setting(0.0, '1', 'gain of band-stop 1 at its centre')
    notch2_frequency: float = setting(0.0, 'Hz', 'band-stop 2 (0: none)')
    notch2_width: float = setting(0.3, '1', 'pole damping (width) of band-stop 2')
    notch2_depth: float = setting(0.0, '1', 'gain of band-stop 2 at its centre')
    current_time: float = setting(125e-6, 's', "current loop's equivalent time constant (two 62.5 us current cycles)")
    symmetrisation_time: float = setting(0.0, 's', "PT1 of the position set point: the speed loop's equivalent "
                                                   "time constant")
    symmetrisation_delay: int = setting(0, '1', 'whole clocks of delay of the position set point')
    speed_feedforward: float = setting(1.0, '1', 'speed feed-forward weight')
    feedforward: FeedForward = setting(unit='1', doc='inverse model (torque feed-forward)', factory=FeedForward)
    qec_amplitude: float = setting(0.0, 'rad/s', 'quadrant-error injection into the speed set point')
    qec_time: float = setting(0.0, 's', 'decay time of the quadrant-error injection')
    relative_kv: float = setting(0.0, '1/s', 'relative-angle loop, P on (phi_A - phi_B)/N')
    relative_kp: float = setting(0.0, 'N.m.s/rad', 'relative-angle loop, PI on its rate, per motor')
    relative_tn: float = setting(0.0, 's', 'integral time of the relative-angle PI (0: P only)')
    tension_torque: float = setting(0.0, 'N.m', 'electrical tension (840D TE3), an option: +T on motor A and -T on '
                                                'motor B over the feed-forward (double drives; 0: none)')
    torque_limit_a: float = setting(20.0, 'N.m', 'peak torque of motor A')
    torque_limit_b: float = setting(20.0, 'N.m', 'peak torque of motor B (double drives)')
    standstill_window: float = setting(0.0, 'rad', 'speed-integrator hold window, at most 0.05 arcsec')
    backlash_compensation: float = setting(0.0, 'rad', 'MD32450-style reversal offset of the set point, total')
    backlash_ramp_time: float = setting(0.01, 's', 'time over which the offset is switched')

    def validate(self, names: dict | None = None) -> None:
        """Raise ``ValueError`` naming the first setting out of its range.

        ``names`` maps a setting to the name the message gives it (the controller FMU's parameter);
        the inverse model's constants are ``feedforward.<name>``.  The C twin is ``servo_check``.
        """
        names = names or {}

        def bad(name, value, allowed):
            raise ValueError(f"servo setting {names.get(name, name)} = {value!r} is out of range; "
                             f"allowed: {allowed}")

        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, float) and not math.isfinite(v):
                bad(f.name, v, "a finite number")
        for f in fields(self.feedforward):
            v = getattr(self.feedforward, f.name)
            if isinstance(v, float) and not math.isfinite(v):
                bad(f"feedforward.{f.name}", v, "a finite number")
        if not self.servo_clock > 0.0:
            bad("servo_clock", self.servo_clock, "> 0 s")
        if not 62.5e-6 * (1 - 1e-12) <= self.servo_clock <= 500e-6 * (1 + 1e-12):
            bad("servo_clock", self.servo_clock, "62.5e-6 ... 5e-4 s")
        for name in ("ipo_cycles", "jerk_cycles", "motor_counts", "table_counts"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < 1:
                bad(name, v, "an integer >= 1")
        for name in ("ipo_cycles", "jerk_cycles"):
            if getattr(self, name) > SERVO_MAX_CYCLES:
                bad(name, getattr(self, name), f"1 ... {SERVO_MAX_CYCLES}")
        if self.loop not in (0, 1):
            bad("loop", self.loop, "0 (semi-closed) or 1 (fully closed)")
        if self.motors not in (1, 2):
            bad("motors", self.motors, "1 or 2")
        if not isinstance(self.symmetrisation_delay, int) or not 0 <= self.symmetrisation_delay <= SERVO_MAX_CYCLES:
            bad("symmetrisation_delay", self.symmetrisation_delay, f"an integer 0 ... {SERVO_MAX_CYCLES}")
        for name in ("total_ratio", "torque_limit_a", "torque_limit_b"):
            if not getattr(self, name) > 0.0:
                bad(name, getattr(self, name), "> 0")
        for name in ("kv", "speed_kp", "speed_tn", "speed_filter_time", "current_time", "symmetrisation_time",
                     "qec_time", "relative_kv", "relative_kp", "relative_tn", "tension_torque",
                     "backlash_compensation",
                     "lowpass_damping", "notch1_depth", "notch2_depth"):
            if not getattr(self, name) >= 0.0:
                bad(name, getattr(self, name), ">= 0")
        if not self.backlash_ramp_time > 0.0:
            bad("backlash_ramp_time", self.backlash_ramp_time, "> 0 s")
        if not 0.0 <= self.standstill_window <= MAX_STANDSTILL_WINDOW:
            bad("standstill_window", self.standstill_window, f"0 ... {MAX_STANDSTILL_WINDOW!r} rad (0.05 arcsec)")
        # the filters check their own frequencies against the Nyquist frequency and their damping
        first_order_lowpass(self.speed_filter_time, self.servo_clock,
                            names.get("speed_filter_time", "speed_filter_time"))
        first_order_lowpass(self.symmetrisation_time, self.servo_clock,
                            names.get("symmetrisation_time", "symmetrisation_time"))
        second_order_lowpass(self.lowpass_frequency, self.lowpass_damping, self.servo_clock,
                             names.get("lowpass_frequency", "lowpass_frequency"))
        band_stop(self.notch1_frequency, self.notch1_width, self.notch1_depth, self.servo_clock,
                  names.get("notch1_frequency", "notch1_frequency"))
        band_stop(self.notch2_frequency, self.notch2_width, self.notch2_depth, self.servo_clock,
                  names.get("notch2_frequency", "notch2_frequency"))
        lag_coefficient(self.current_time, self.servo_clock)


#: Unit of every setting (for reports; angles and speeds at the table, torques per motor).
SETTING_UNITS = units(ServoSettings)


def clip(x: float, low: float, high: float) -> float:
    """x limited to [low, high] (low wins if low > high)."""
    if x > high:
        x = high
    if x < low:
        x = low
    return x


def sign_of(x: float) -> int:
    """-1, 0 or +1."""
    if x > 0.0:
        return 1
    if x < 0.0:
        return -1
    return 0


class IndustrialServo:
    """The servo's state and its clock step :meth:`step` (see the module docstring)."""

    def __init__(self, settings: ServoSettings):
        settings.validate()
        self.s = settings
        dt = settings.servo_clock
        self.speed_filter = first_order_lowpass(settings.speed_filter_time, dt)
        self.relative_filter = self.speed_filter
        self.symmetrisation = first_order_lowpass(settings.symmetrisation_time, dt)
        self.current_filters = (second_order_lowpass(settings.lowpass_frequency, settings.lowpass_damping, dt),
                                band_stop(settings.notch1_frequency, settings.notch1_width, settings.notch1_depth, dt),
                                band_stop(settings.notch2_frequency, settings.notch2_width, settings.notch2_depth, dt))
        self.lag = lag_coefficient(settings.current_time, dt)
        self.qec_decay = math.exp(-dt / settings.qec_time) if settings.qec_time > 0.0 else 0.0
        self.integral_gain = settings.speed_kp * dt / settings.speed_tn if settings.speed_tn > 0.0 else 0.0
        self.relative_integral_gain = (settings.relative_kp * dt / settings.relative_tn
                                       if settings.relative_tn > 0.0 else 0.0)
        self.backlash_step = settings.backlash_compensation * dt / settings.backlash_ramp_time
        self.reset()

    def reset(self) -> None:
        """Back to the state before the first clock."""
        self.tick = 0
        self.jerk_angles = []
        self.jerk_speeds = []
        self.p0 = self.v0 = self.p1 = self.v1 = 0.0
        self.started = False
        self.sym_delay = [0.0] * (self.s.symmetrisation_delay + 1)
        self.sym_state = BiquadState(self.symmetrisation)
        self.speed_state = BiquadState(self.speed_filter)
        self.relative_state = BiquadState(self.relative_filter)
        self.filter_states = [BiquadState(c) for c in self.current_filters]
        self.last_motor = 0.0
        self.last_relative = 0.0
        self.integral = 0.0
        self.relative_integral = 0.0
        self.direction = 0
        self.qec = 0.0
        self.backlash_offset = 0.0
        self.torque_a = 0.0
        self.torque_b = 0.0
        # telemetry of the last clock: the position loop's (symmetrised) set point and its error
        self.reference = 0.0
        self.speed_reference = 0.0
        self.error = 0.0
        self.speed_error = 0.0
        self.feedback_torque = 0.0
        self.saturated = False
        self.holding = False

    # --- 1. interpolator and fine interpolation -----------------------------------------
    def _ipo_sample(self, angle: float, speed: float) -> None:
        """Take an IPO set point: jerk filter, then shift the fine interpolator's segment."""
        m = self.s.jerk_cycles
        if not self.started:  # the axis was at rest at the first set point
            self.jerk_angles = [angle] * m
            self.jerk_speeds = [0.0] * m
        self.jerk_angles = self.jerk_angles[1:] + [angle]
        self.jerk_speeds = self.jerk_speeds[1:] + [speed]
        p = 0.0
        v = 0.0
        for i in range(m):
            p += self.jerk_angles[i]
            v += self.jerk_speeds[i]
        p = p / m
        v = v / m
        if not self.started:  # the first segment starts at rest at the first point
            self.p1, self.v1 = p, 0.0
            self.started = True
        self.p0, self.v0 = self.p1, self.v1
        self.p1, self.v1 = p, v

    def _fine(self, phase: int) -> tuple[float, float, float]:
        """Cubic Hermite set point (angle [rad], speed [rad/s], acceleration [rad/s^2]) at clock ``phase``."""
        n = self.s.ipo_cycles
        period = n * self.s.servo_clock
        tau = phase / n
        t2 = tau * tau
        t3 = t2 * tau
        h00 = 2.0 * t3 - 3.0 * t2 + 1.0
        h10 = t3 - 2.0 * t2 + tau
        h01 = 3.0 * t2 - 2.0 * t3
        h11 = t3 - t2
        d00 = 6.0 * t2 - 6.0 * tau
        d10 = 3.0 * t2 - 4.0 * tau + 1.0
        d11 = 3.0 * t2 - 2.0 * tau
        e00 = 12.0 * tau - 6.0
        e10 = 6.0 * tau - 4.0
        e11 = 6.0 * tau - 2.0
        p0, v0, p1, v1 = self.p0, self.v0 * period, self.p1, self.v1 * period
        if p0 == p1 and v0 == 0.0 and v1 == 0.0:  # at rest: exactly the held point
            return p0, 0.0, 0.0
        # the derivatives of h01 are minus those of h00: (p0 - p1) carries both
        angle = h00 * p0 + h01 * p1 + h10 * v0 + h11 * v1
        speed = (d00 * (p0 - p1) + d10 * v0 + d11 * v1) / period
        accel = (e00 * (p0 - p1) + e10 * v0 + e11 * v1) / (period * period)
        return angle, speed, accel

    # --- the clock -------------------------------------------------------------------------
    def step(self, ipo_angle: float, ipo_speed: float, motor_a: float, motor_b: float, table: float
             ) -> tuple[float, float]:
        """One servo clock: IPO set point (read every ``ipo_cycles`` clocks) and the measured angles
        (motor A, motor B [rad at the motor], table [rad]) -> motor torques (T_A, T_B) [N.m]."""
        s = self.s
        n = s.total_ratio
        dt = s.servo_clock
        phase = self.tick % s.ipo_cycles
        if phase == 0:
            self._ipo_sample(ipo_angle, ipo_speed)
        angle, speed, accel = self._fine(phase)
        # encoders
        qa = quantize(motor_a, s.motor_counts)
        if s.motors == 2:
            qb = quantize(motor_b, s.motor_counts)
            motor = 0.5 * (qa + qb) / n
            relative = (qa - qb) / n
        else:
            motor = qa / n
            relative = 0.0
        measured = motor if s.loop == 0 else quantize(table, s.table_counts)
        if self.tick == 0:
            self.last_motor = motor
            self.last_relative = relative
        # direction of the set point, quadrant-error and backlash compensation
        new_direction = sign_of(speed)
        self.qec = self.qec * self.qec_decay
        if new_direction != 0 and new_direction != self.direction:
            if self.direction != 0:
                self.qec = new_direction * s.qec_amplitude
            self.direction = new_direction
        if s.backlash_compensation > 0.0:
            target = 0.5 * s.backlash_compensation * self.direction
            self.backlash_offset += clip(target - self.backlash_offset, -self.backlash_step, self.backlash_step)
        # symmetrised position set point
        self.sym_delay = self.sym_delay[1:] + [angle + self.backlash_offset]
        sym = self.sym_state.step(self.sym_delay[0])
        # position loop
        error = sym - measured
        speed_set = s.kv * error + s.speed_feedforward * speed + self.qec
        # speed loop on the mean motor speed
        actual = self.speed_state.step((motor - self.last_motor) / dt)
        self.last_motor = motor
        speed_error = speed_set - actual
        holding = speed == 0.0 and accel == 0.0 and abs(error) < s.standstill_window
        fb = s.speed_kp * speed_error + self.integral
        for state in self.filter_states:
            fb = state.step(fb)
        # feed-forward and the relative-angle loop
        ff_a, ff_b = motor_torques(s.feedforward, speed, accel)
        if s.motors == 2:
            if s.tension_torque != 0.0:  # electrical tension, an option: the motors pull against each other
                ff_a += s.tension_torque
                ff_b -= s.tension_torque
            rel_rate = self.relative_state.step((relative - self.last_relative) / dt)
            self.last_relative = relative
            rel_error = -s.relative_kv * relative - rel_rate
            d = s.relative_kp * rel_error + self.relative_integral
            limit_a = s.torque_limit_a
            limit_b = s.torque_limit_b
            base_a = clip(ff_a + d, -limit_a, limit_a)
            base_b = clip(ff_b - d, -limit_b, limit_b)
            half = 0.5 * fb
            low = max(-limit_a - base_a, -limit_b - base_b)
            high = min(limit_a - base_a, limit_b - base_b)
            common = clip(half, low, high)
            saturated = common != half
            rel_saturated = base_a != ff_a + d or base_b != ff_b - d
            if not (rel_saturated and rel_error * d > 0.0):
                self.relative_integral += self.relative_integral_gain * rel_error
            cmd_a = base_a + common
            cmd_b = base_b + common
        else:
            total = ff_a + fb
            cmd_a = clip(total, -s.torque_limit_a, s.torque_limit_a)
            cmd_b = 0.0
            saturated = cmd_a != total
        if not holding and not (saturated and speed_error * fb > 0.0):
            self.integral += self.integral_gain * speed_error
        # current loop
        self.torque_a += self.lag * (cmd_a - self.torque_a)
        self.torque_b += self.lag * (cmd_b - self.torque_b)
        self.tick += 1
        self.reference, self.speed_reference, self.error = sym, speed, error
        self.speed_error, self.feedback_torque, self.saturated, self.holding = speed_error, fb, saturated, holding
        return self.torque_a, self.torque_b
