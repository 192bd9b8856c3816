"""Closed position loop around the plant FMU: reference, encoder, PID, torque distribution.

``run_loop`` drives a :class:`harness.master.Master` with a callback that, at
every communication point t_k = k h, reads the plant outputs, forms the
measured table angle (semi- or fully closed loop, quantised encoders), steps
the controller and maps its output through the torque-distribution law.  The
controller is a position PID (``LoopConfig.gains``) or, when
``LoopConfig.cascade`` is given, a P position loop around a PI velocity loop
on motor A's encoder (:class:`harness.controllers.CascadeController`).  The
returned record is the master's structured array with ``reference``,
``measured``, ``u`` and ``load`` columns added.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from numpy.lib import recfunctions as rfn

from harness.controllers import CascadeController, CascadeGains, DiscretePID, PIDGains
from harness.encoders import MOTOR_COUNTS, TABLE_COUNTS, feedback_angle, motor_angle

#: t [s] -> (table angle reference [rad], table speed reference [rad/s])
Reference = Callable[[float], tuple[float, float]]


@dataclass
class LoopConfig:
    """A closed-loop configuration: gains, feedback, limits and torque law."""

    gains: PIDGains
    law: Callable
    loop: str = "full"
    total_ratio: float = 240.0
    torque_limit: float = 20.0
    antiwindup: str = "clamping"
    k_ff: float = 0.0
    motor_counts: int = MOTOR_COUNTS
    table_counts: int = TABLE_COUNTS
    step: float = 1e-3
    plant: dict = field(default_factory=dict)
    #: speed [rad/s] below which the direction signal passed to the law fades linearly to 0
    #: (0: a pure sign); it scales direction-dependent friction feed-forward near a stop
    ff_fade_speed: float = 0.0
    #: P-PI cascade (position loop on the ``loop`` encoder, velocity loop on motor A); replaces ``gains``
    cascade: CascadeGains | None = None
    #: motor encoders of the semi-closed loop and the velocity loop: 1 (motor A) or 2 (mean of A and B)
    motors: int = 1
    #: samples of computation delay: 0 applies the torques computed at t_k over [t_k, t_k+1);
    #: 1 applies them one step later (a controller that publishes at the end of its step, like
    #: PositionController.fmu); the torques before the first computed ones are 0
    delay: int = 0

    def controller(self):
        """A fresh controller for this configuration (PID or cascade)."""
        if self.cascade is not None:
            return CascadeController(self.cascade, self.step, u_max=self.torque_limit, antiwindup=self.antiwindup)
        return DiscretePID(self.gains, self.step, u_max=self.torque_limit, antiwindup=self.antiwindup,
                           k_ff=self.k_ff)


def run_loop(master, config: LoopConfig, reference: Reference, stop_time: float,
             load: Callable[[float], float] | None = None, progress=None) -> np.ndarray:
    """Co-simulate the loop; return the record (time, inputs, outputs, reference, measured, u, load)."""
    controller = config.controller()
    if hasattr(config.law, "reset"):
        config.law.reset()
    if config.delay not in (0, 1):
        raise ValueError(f"delay must be 0 or 1 samples, not {config.delay!r}")
    extra = {"reference": [], "measured": [], "u": [], "load": []}
    last_motor = []
    pending = [(0.0, 0.0)]

    def inputs(t, y):
        ref, v_ref = reference(t)
        meas = feedback_angle(y, config.loop, config.total_ratio, config.motor_counts, config.table_counts,
                              config.motors)
        if config.cascade is not None:
            motor = motor_angle(y, config.total_ratio, config.motor_counts, config.motors)
            speed = (motor - last_motor[0]) / config.step if last_motor else 0.0
            last_motor[:] = [motor]
            u = controller.step(ref - meas, v_ref, speed)
        else:
            u = controller.step(ref - meas, v_ref)
        if config.ff_fade_speed > 0:
            direction = max(-1.0, min(1.0, v_ref / config.ff_fade_speed))
        else:
            direction = 0 if abs(v_ref) < 1e-9 else (1 if v_ref > 0 else -1)
        ta, tb = config.law(u, direction, y)
        if config.delay:
            (ta, tb), pending[0] = pending[0], (ta, tb)
        tl = load(t) if load is not None else 0.0
        for key, val in (("reference", ref), ("measured", meas), ("u", u), ("load", tl)):
            extra[key].append(val)
        return {"motorA.torque": ta, "motorB.torque": tb, "table.loadTorque": tl}

    data = master.run(stop_time, config.step, inputs, parameters=config.plant, progress=progress)
    return rfn.append_fields(data, list(extra), [np.array(v) for v in extra.values()], usemask=False)


def move_profile(start: float, end: float, t0: float, v_max: float, a_max: float) -> Reference:
    """Trapezoidal (or triangular) move from ``start`` to ``end`` [rad] beginning at ``t0`` [s]."""
    dist = end - start
    sign = 1.0 if dist >= 0 else -1.0
    d = abs(dist)
    t_acc = v_max / a_max
    if a_max * t_acc ** 2 > d:  # triangular
        t_acc = math.sqrt(d / a_max)
        v_peak = a_max * t_acc
        t_flat = 0.0
    else:
        v_peak = v_max
        t_flat = (d - a_max * t_acc ** 2) / v_max

    def ref(t: float) -> tuple[float, float]:
        tau = t - t0
        if tau <= 0:
            return start, 0.0
        if tau < t_acc:
            return start + sign * 0.5 * a_max * tau ** 2, sign * a_max * tau
        if tau < t_acc + t_flat:
            return start + sign * (0.5 * a_max * t_acc ** 2 + v_peak * (tau - t_acc)), sign * v_peak
        td = tau - t_acc - t_flat
        if td < t_acc:
            pos = 0.5 * a_max * t_acc ** 2 + v_peak * t_flat + v_peak * td - 0.5 * a_max * td ** 2
            return start + sign * pos, sign * (v_peak - a_max * td)
        return end, 0.0

    ref.duration = 2 * t_acc + t_flat  # type: ignore[attr-defined]
    return ref


def sequence(moves, start: float, v_max: float, a_max: float) -> tuple[Reference, list[float]]:
    """Chain point-to-point moves from ``start`` [rad].

    ``moves`` is a list of ``(target, hold)`` or ``(target, hold, v_max, a_max)``:
    each move ends at ``target`` [rad] and holds it for ``hold`` [s]; speed
    [rad/s] and acceleration [rad/s^2] default to the given ones.  Returns
    the reference and, for each move, the time at which its hold ends.
    """
    segments, read_times = [], []
    t, pos = 0.0, start
    for move in moves:
        target, hold = move[0], move[1]
        v, a = (move[2], move[3]) if len(move) > 2 else (v_max, a_max)
        prof = move_profile(pos, target, t, v, a)
        segments.append((t, prof))
        t += prof.duration + hold  # type: ignore[attr-defined]
        read_times.append(t)
        pos = target

    def ref(time: float) -> tuple[float, float]:
        for t0, prof in reversed(segments):
            if time >= t0:
                return prof(time)
        return start, 0.0

    return ref, read_times
