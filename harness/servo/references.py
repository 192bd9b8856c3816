"""Reference trajectories of the table [rad, rad/s]: point-to-point moves, sequences, sine and triangle."""
from __future__ import annotations

import bisect
import math
from typing import Callable

#: t [s] -> (table angle reference [rad], table speed reference [rad/s])
Reference = Callable[[float], tuple[float, float]]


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

    starts = [t0 for t0, _ in segments]  # non-decreasing: each move starts where the last one's hold ends

    def ref(time: float) -> tuple[float, float]:
        # the last move begun by ``time`` (an ISO 230-2 test has ~200 moves: a bisection, not a scan)
        i = bisect.bisect_right(starts, time) - 1
        if i >= 0 and time >= starts[i]:  # False for a NaN time, which no move has begun by
            return segments[i][1](time)
        return start, 0.0

    return ref, read_times


def sine_reference(amplitude: float, frequency: float, ramp: float = 0.0):
    """theta = A e(t) sin(2 pi f t) [rad] and its velocity, from rest.

    ``ramp`` [s] > 0 fades the amplitude in with e(t) = x^2 (3 - 2 x), x = t / ramp (e = 1 after it), so
    the reference starts at rest with zero speed and finite jerk; 0 gives the plain sine.
    """
    w = 2 * math.pi * frequency

    def ref(t: float) -> tuple[float, float]:
        s, c = math.sin(w * t), math.cos(w * t)
        if ramp > 0.0 and t < ramp:
            x = max(t, 0.0) / ramp
            e, de = x * x * (3.0 - 2.0 * x), 6.0 * x * (1.0 - x) / ramp
            return amplitude * e * s, amplitude * (de * s + e * w * c)
        return amplitude * s, amplitude * w * c

    return ref


def triangle_reference(amplitude: float, speed: float, accel: float, cycles: int):
    """Triangular reference between -A and +A at ``speed`` [rad/s], reversals rounded by ``accel``."""
    moves = [(amplitude, 0.0)] + [(-amplitude, 0.0), (amplitude, 0.0)] * cycles
    ref, reads = sequence(moves, 0.0, speed, accel)
    return ref, reads[-1]
