"""Position controller for the rotary table, in the standard library only (runs inside an FMU).

The same discrete controllers and torque-distribution laws as the harness
(``harness/servo/controllers.py``, ``harness/servo/laws.py``, which build them
with python-control), written as explicit difference equations so that the
FMU needs no numpy or python-control at run time.  Tustin's method at the
sample time T gives, for C(s) = Kp + Ki/s + Kd s/(T_f s + 1):

    d_k = a d_{k-1} + b (e_k - e_{k-1}),  a = (2T_f - T)/(2T_f + T),  b = 2 K_d/(2T_f + T)
    u_k = Kp e_k + d_k + s_k + (Ki T / 2) e_k,   s_{k+1} = s_k + Ki T e_k

(s: the integrator state in output units).  ``tests/double_worm_drive/test_controller.py``
checks every piece against the harness, sample by sample.

:meth:`PID.update` advances a controller by one sample; :meth:`PID.output`
evaluates the same sample without changing the state.
"""
from __future__ import annotations

import math

TWO_PI = 2.0 * math.pi


def quantize(angle: float, counts_per_rev: int) -> float:
    """Nearest whole encoder count [rad] (as ``harness.servo.encoders.quantize``)."""
    inc = TWO_PI / counts_per_rev
    return inc * math.floor(angle / inc + 0.5)


class PID:
    """Discrete PID (Tustin) with saturation at +-u_max and clamping or back-calculation anti-windup."""

    def __init__(self, kp: float, ki: float, kd: float, tf: float, dt: float, u_max: float,
                 antiwindup: int = 0, k_ff: float = 0.0):
        if dt <= 0 or u_max <= 0 or tf <= 0:
            raise ValueError(f"sample time, torque limit and derivative filter must be positive "
                             f"(dt={dt!r}, u_max={u_max!r}, tf={tf!r})")
        self.kp, self.ki, self.kd, self.dt, self.u_max, self.k_ff = kp, ki, kd, dt, u_max, k_ff
        self.antiwindup = antiwindup
        self.a = (2 * tf - dt) / (2 * tf + dt)
        self.b = 2 * kd / (2 * tf + dt)
        ti = kp / ki if (ki and kp) else 1.0
        td = kd / kp if (kp and kd) else 0.0
        self.tracking_time = math.sqrt(ti * td) if td else ti
        self.reset()

    def reset(self) -> None:
        self.d = 0.0        # filtered derivative output
        self.e_prev = 0.0   # previous error
        self.s = 0.0        # integrator state [output units]

    def _raw(self, e: float, v_ref: float) -> float:
        d = self.a * self.d + self.b * (e - self.e_prev) if self.kd else 0.0
        u = self.kp * e + d + self.k_ff * v_ref
        if self.ki:
            u += self.s + 0.5 * self.ki * self.dt * e
        return u

    def output(self, e: float, v_ref: float = 0.0) -> float:
        """Saturated output for error ``e`` now, without changing the state."""
        return min(self.u_max, max(-self.u_max, self._raw(e, v_ref)))

    def update(self, e: float, v_ref: float = 0.0) -> float:
        """Output for ``e`` and advance the state; returns the saturated output."""
        u = self._raw(e, v_ref)
        u_sat = min(self.u_max, max(-self.u_max, u))
        if self.kd:
            self.d = self.a * self.d + self.b * (e - self.e_prev)
        self.e_prev = e
        if self.ki:
            if self.antiwindup == 0:
                if not (u_sat != u and e * u > 0):
                    self.s += self.ki * self.dt * e
            else:
                e_i = e + (u_sat - u) / (self.ki * self.tracking_time)
                self.s += self.ki * self.dt * e_i
        return u_sat


class Controller:
    """Measured angle -> torque demand u: a position PID, or a P position loop around a PI velocity loop.

    ``kind`` 0: PID on the position error.  ``kind`` 1: cascade,
    v_cmd = Kv e + v_ref, u = PI(v_cmd - v_meas), v_meas the backward
    difference of the motor angle referred to the table.
    """

    def __init__(self, kind: int, pid: PID, kv: float = 0.0):
        self.kind, self.pid, self.kv = kind, pid, kv
        self.last_motor = None

    def reset(self) -> None:
        self.pid.reset()
        self.last_motor = None

    def _error(self, e: float, v_ref: float, motor: float) -> tuple[float, float]:
        if self.kind == 0:
            return e, v_ref
        speed = 0.0 if self.last_motor is None else (motor - self.last_motor) / self.pid.dt
        return self.kv * e + v_ref - speed, 0.0

    def update(self, e: float, v_ref: float, motor: float) -> float:
        u = self.pid.update(*self._error(e, v_ref, motor))
        self.last_motor = motor
        return u


class Law:
    """Torque distribution u -> (T_A, T_B) (as ``harness.servo.laws``).

    kind 0 single motor; 1 direction split (hold, drag); 2 electrical bias
    (bias, optional fade torque); 3 synchronised pair (relative-angle PID
    ``sync``, hold, drag).
    """

    def __init__(self, kind: int, hold: float = 0.0, drag: float = 0.0, bias: float = 0.0, fade: float = 0.0,
                 sync: PID | None = None, total_ratio: float = 1.0, motor_counts: int = 2 ** 20):
        if kind == 3 and sync is None:
            raise ValueError("the synchronised-pair law needs its relative-angle PID")
        self.kind, self.hold, self.drag, self.bias, self.fade = kind, hold, drag, bias, fade
        self.sync, self.total_ratio, self.motor_counts = sync, total_ratio, motor_counts

    def reset(self) -> None:
        if self.sync is not None:
            self.sync.reset()

    def _rel(self, phi_a: float, phi_b: float) -> float:
        return (quantize(phi_a, self.motor_counts) - quantize(phi_b, self.motor_counts)) / self.total_ratio

    def _torques(self, u: float, direction: float, d: float) -> tuple[float, float]:
        if self.kind == 0:
            return u, 0.0
        if self.kind == 1:
            drag = direction * self.drag
            return max(u, 0.0) + self.hold + drag, min(u, 0.0) - self.hold + drag
        if self.kind == 2:
            tb = self.bias if self.fade <= 0 else self.bias * max(0.0, 1.0 - abs(u) / self.fade)
            return 0.5 * u + tb, 0.5 * u - tb
        common = 0.5 * u + direction * self.drag
        return common + d + self.hold, common - d - self.hold

    def update(self, u: float, direction: float, phi_a: float, phi_b: float) -> tuple[float, float]:
        d = self.sync.update(-self._rel(phi_a, phi_b)) if self.kind == 3 else 0.0
        return self._torques(u, direction, d)


def direction_of(v_ref: float, fade_speed: float) -> float:
    """Direction signal for the laws: sign of v_ref, or faded linearly below ``fade_speed`` [rad/s]."""
    if fade_speed > 0:
        return max(-1.0, min(1.0, v_ref / fade_speed))
    return 0.0 if abs(v_ref) < 1e-9 else (1.0 if v_ref > 0 else -1.0)


def reference(source: int, t: float, angle_in: float, speed_in: float, amplitude: float, frequency: float,
              start: float) -> tuple[float, float]:
    """Table angle [rad] and speed [rad/s] set points: 0 from the inputs, 1 sine, 2 step at ``start``."""
    if source == 0:
        return angle_in, speed_in
    if source == 1:
        w = TWO_PI * frequency
        tau = t - start
        if tau < 0:
            return 0.0, 0.0
        return amplitude * math.sin(w * tau), amplitude * w * math.cos(w * tau)
    return (amplitude if t >= start else 0.0), 0.0
