"""Discrete PID position controller built with python-control, stepped sample by sample.

    C(s) = Kp + Ki / s + Kd s / (T_f s + 1)        [N.m per rad of table-angle error]

discretised with Tustin's method at the communication step.  python-control
designs the controller as two discrete state-space systems, the PD part and
the integrator, whose sum is exactly ``c2d(C, dt, 'tustin')`` (Tustin is
linear), so the integrator state can be managed for anti-windup.  The
controller steps on plain floats from their (A, B, C, D) matrices, taken once
at construction: a sample costs microseconds, and
``tests/harness/servo/test_controllers.py`` keeps it equal to python-control's
``forced_response`` to 1e-12:

* ``antiwindup="clamping"`` (default): conditional integration — the
  integrator state is not advanced in a sample where the output saturates and
  the error would drive it further into saturation;
* ``antiwindup="backcalculation"``: the integrator input gets
  (u_sat - u) / (Ki T_t) added, which bleeds the integrator at the rate 1/T_t.

The output is clipped to ``+-u_max`` (the motor torque limit).  A velocity
feed-forward ``k_ff * v_ref`` can be added before saturation.

:class:`CascadeController` is the structure of industrial servo axes: a
proportional position loop whose output, plus the reference velocity, is the
set point of a PI velocity loop closed on the motor encoder (collocated with
the motor torque):

    v_cmd = Kv (theta_ref - theta_meas) + v_ref          [rad/s at the table]
    u     = Kp_v (v_cmd - v_meas) + Ki_v int(v_cmd - v_meas) dt   [N.m]

The velocity PI is a :class:`DiscretePID` (Tustin, same saturation and
anti-windup); v_meas is the backward difference of the quantised motor angle
divided by the total ratio.
"""
from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np


@dataclass(frozen=True)
class PIDGains:
    """Continuous PID gains: kp [N.m/rad], ki [N.m/(rad.s)], kd [N.m.s/rad], tf [s] derivative filter."""

    kp: float
    ki: float = 0.0
    kd: float = 0.0
    tf: float = 1e-3

    def transfer_function(self) -> ct.TransferFunction:
        """C(s) as a python-control transfer function."""
        s = ct.tf("s")
        c = ct.tf([self.kp], [1])
        if self.ki:
            c = c + self.ki / s
        if self.kd:
            c = c + self.kd * s / (self.tf * s + 1)
        return c


def _matrices(sys: ct.StateSpace) -> tuple:
    """(A, B, C, D) of a SISO state space as nested float lists: A[i][j], B[i], C[j], D."""
    a, b, c, d = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    n = a.shape[0]
    return ([[float(a[i, j]) for j in range(n)] for i in range(n)], [float(b[i, 0]) for i in range(n)],
            [float(c[0, j]) for j in range(n)], float(d[0, 0]))


def _output(m: tuple, x: list, e: float) -> float:
    """y = C x + D e."""
    _, _, c, d = m
    y = 0.0
    for cj, xj in zip(c, x):
        y += cj * xj
    return y + d * e


def _update(m: tuple, x: list, e: float) -> list:
    """x' = A x + B e."""
    a, b, _, _ = m
    out = []
    for row, bi in zip(a, b):
        v = 0.0
        for aij, xj in zip(row, x):
            v += aij * xj
        out.append(v + bi * e)
    return out


class DiscretePID:
    """PID stepped from its discrete state-space form on plain floats, with saturation and anti-windup.

    Parameters
    ----------
    gains : PIDGains
    dt : sample time [s] (the communication step)
    u_max : output limit [N.m]
    antiwindup : "clamping" or "backcalculation"
    tracking_time : T_t [s] for back-calculation (default sqrt(Td Ti), or Ti)
    k_ff : velocity feed-forward gain [N.m.s/rad]
    """

    def __init__(self, gains: PIDGains, dt: float, u_max: float = np.inf, antiwindup: str = "clamping",
                 tracking_time: float | None = None, k_ff: float = 0.0):
        if dt <= 0:
            raise ValueError(f"sample time {dt!r} must be positive")
        if antiwindup not in ("clamping", "backcalculation"):
            raise ValueError(f"antiwindup must be 'clamping' or 'backcalculation', not {antiwindup!r}")
        if u_max <= 0:
            raise ValueError(f"torque limit {u_max!r} must be positive")
        self.gains, self.dt, self.u_max, self.antiwindup, self.k_ff = gains, dt, u_max, antiwindup, k_ff
        s = ct.tf("s")
        pd = ct.tf([gains.kp], [1]) + (gains.kd * s / (gains.tf * s + 1) if gains.kd else 0)
        self.pd = ct.ss(ct.c2d(ct.tf(pd), dt, "tustin")) if gains.kd else ct.ss([], [], [], [[gains.kp]], dt)
        self.integrator = ct.ss(ct.c2d(gains.ki / s, dt, "tustin")) if gains.ki else None
        if tracking_time is None and gains.ki:
            ti = gains.kp / gains.ki if gains.kp else 1.0
            td = gains.kd / gains.kp if gains.kp and gains.kd else 0.0
            tracking_time = float(np.sqrt(ti * td)) if td else ti
        self.tracking_time = tracking_time
        self.discrete = ct.c2d(gains.transfer_function(), dt, "tustin")
        self._pd = _matrices(self.pd)
        self._i = _matrices(self.integrator) if self.integrator is not None else None
        self.reset()

    def reset(self) -> None:
        """Zero every controller state."""
        self.x_pd = [0.0] * self.pd.nstates
        self.x_i = [0.0] * self.integrator.nstates if self.integrator is not None else None
        self.saturated = False

    def step(self, error: float, v_ref: float = 0.0) -> float:
        """One sample: error [rad] -> saturated torque demand [N.m]."""
        u = _output(self._pd, self.x_pd, error)
        self.x_pd = _update(self._pd, self.x_pd, error)
        if self._i is not None:
            u += _output(self._i, self.x_i, error)
        u += self.k_ff * v_ref
        u_sat = min(self.u_max, max(-self.u_max, u))
        self.saturated = u_sat != u
        if self._i is not None:
            if self.antiwindup == "clamping":
                if not (self.saturated and error * u > 0):
                    self.x_i = _update(self._i, self.x_i, error)
            else:
                e_i = error + (u_sat - u) / (self.gains.ki * self.tracking_time)
                self.x_i = _update(self._i, self.x_i, e_i)
        return u_sat


@dataclass(frozen=True)
class CascadeGains:
    """Position gain kv [1/s]; velocity PI kp_v [N.m.s/rad], ki_v [N.m/rad] (table-referred speed)."""

    kv: float
    kp_v: float
    ki_v: float = 0.0

    @property
    def velocity_pi(self) -> PIDGains:
        return PIDGains(kp=self.kp_v, ki=self.ki_v)


class CascadeController:
    """P position loop around a PI velocity loop, stepped once per sample.

    ``step(error, v_ref, velocity)``: position error [rad], reference velocity
    [rad/s] and measured velocity [rad/s], all at the table; returns the
    saturated torque demand [N.m].
    """

    def __init__(self, gains: CascadeGains, dt: float, u_max: float = np.inf, antiwindup: str = "clamping"):
        if gains.kv < 0 or gains.kp_v <= 0 or gains.ki_v < 0:
            raise ValueError(f"cascade gains must be kv >= 0, kp_v > 0, ki_v >= 0, not {gains}")
        self.gains = gains
        self.velocity_loop = DiscretePID(gains.velocity_pi, dt, u_max=u_max, antiwindup=antiwindup)

    def reset(self) -> None:
        self.velocity_loop.reset()

    @property
    def saturated(self) -> bool:
        return self.velocity_loop.saturated

    def step(self, error: float, v_ref: float = 0.0, velocity: float = 0.0) -> float:
        v_cmd = self.gains.kv * error + v_ref
        return self.velocity_loop.step(v_cmd - velocity)
