"""Discrete filters of the servo: Tustin's method with prewarping, stepped sample by sample on floats.

Every filter is a biquad in transposed direct form II,

    y_k = b0 x_k + s1,   s1 <- b1 x_k - a1 y_k + s2,   s2 <- b2 x_k - a2 y_k,

which is the state-space realisation A = [[-a1, 1], [-a2, 0]],
B = [b1 - a1 b0, b2 - a2 b0], C = [1, 0], D = b0 (``tests/double_worm_drive/control``
steps python-control's ``forced_response`` of exactly that realisation beside it).
A continuous prototype (n2 s^2 + n1 s + n0) / (d2 s^2 + d1 s + d0) is mapped
with s = K (z - 1) / (z + 1), K = w0 / tan(w0 T / 2): the response at the
prewarping frequency w0 (the filter's own corner or notch) is exact.

* :func:`first_order_lowpass`: 1 / (T s + 1), prewarped at 1 / T;
* :func:`second_order_lowpass`: w0^2 / (s^2 + 2 zeta w0 s + w0^2), the PT2 current-set-point filter;
* :func:`band_stop`: (s^2 + 2 zeta_z w0 s + w0^2) / (s^2 + 2 zeta_p w0 s + w0^2), a notch of
  depth zeta_z / zeta_p at w0 and width set by zeta_p.

A filter whose corner is at or above the Nyquist frequency pi / T, or whose
damping is negative, is refused (``ValueError`` naming the quantity).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

#: A filter that passes its input unchanged (b0 = 1).
IDENTITY = (1.0, 0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Biquad:
    """Coefficients (b0, b1, b2, a1, a2) of a discrete biquad, a0 = 1."""

    b0: float
    b1: float
    b2: float
    a1: float
    a2: float

    def state_space(self) -> tuple:
        """(A, B, C, D) of the transposed-direct-form-II realisation this module steps."""
        return ([[-self.a1, 1.0], [-self.a2, 0.0]], [self.b1 - self.a1 * self.b0, self.b2 - self.a2 * self.b0],
                [1.0, 0.0], self.b0)


class BiquadState:
    """The two delay states of one :class:`Biquad`, stepped by :meth:`step`."""

    def __init__(self, coefficients: Biquad):
        self.c = coefficients
        self.s1 = 0.0
        self.s2 = 0.0

    def reset(self, value: float = 0.0) -> None:
        """Set the states to the steady state for a constant input ``value`` (0: at rest)."""
        c = self.c
        gain = (c.b0 + c.b1 + c.b2) / (1.0 + c.a1 + c.a2)
        y = gain * value
        self.s2 = c.b2 * value - c.a2 * y
        self.s1 = y - c.b0 * value

    def step(self, x: float) -> float:
        """One sample: input ``x`` -> output; advances the states."""
        c = self.c
        y = c.b0 * x + self.s1
        self.s1 = c.b1 * x - c.a1 * y + self.s2
        self.s2 = c.b2 * x - c.a2 * y
        return y


def _check(name: str, frequency: float, damping: float, dt: float) -> float:
    """Prewarping constant K = w0 / tan(w0 dt / 2) [1/s] after the range checks."""
    if not dt > 0.0 or not math.isfinite(dt):
        raise ValueError(f"{name}: sample time {dt!r} s must be positive and finite")
    nyquist = 1.0 / (2.0 * dt)
    if not (frequency > 0.0 and frequency < nyquist):
        raise ValueError(f"{name}: frequency {frequency!r} Hz must lie in (0, {nyquist!r}) Hz, below the Nyquist "
                         f"frequency of the {dt!r} s clock")
    if not (damping >= 0.0 and math.isfinite(damping)):
        raise ValueError(f"{name}: damping {damping!r} must be finite and >= 0")
    w0 = 2.0 * math.pi * frequency
    return w0 / math.tan(0.5 * w0 * dt)


def _bilinear(n2: float, n1: float, n0: float, d2: float, d1: float, d0: float, k: float) -> Biquad:
    """Biquad of (n2 s^2 + n1 s + n0) / (d2 s^2 + d1 s + d0) under s = k (z - 1) / (z + 1)."""
    kk = k * k
    a0 = d2 * kk + d1 * k + d0
    return Biquad((n2 * kk + n1 * k + n0) / a0, (2.0 * n0 - 2.0 * n2 * kk) / a0, (n2 * kk - n1 * k + n0) / a0,
                  (2.0 * d0 - 2.0 * d2 * kk) / a0, (d2 * kk - d1 * k + d0) / a0)


def first_order_lowpass(time_constant: float, dt: float, name: str = "low-pass") -> Biquad:
    """1 / (T s + 1) at the sample time ``dt`` [s]; ``time_constant`` T [s], 0 gives :data:`IDENTITY`."""
    if time_constant == 0.0:
        return Biquad(*IDENTITY)
    if not (time_constant > 0.0 and math.isfinite(time_constant)):
        raise ValueError(f"{name}: time constant {time_constant!r} s must be >= 0 and finite")
    k = _check(name, 1.0 / (2.0 * math.pi * time_constant), 1.0, dt)
    # first order: (z + 1) / ((1 + T k) z + (1 - T k)), without the common factor (z + 1) that the
    # second-order map would leave as a pole at z = -1
    a0 = 1.0 + time_constant * k
    return Biquad(1.0 / a0, 1.0 / a0, 0.0, (1.0 - time_constant * k) / a0, 0.0)


def second_order_lowpass(frequency: float, damping: float, dt: float, name: str = "low-pass") -> Biquad:
    """w0^2 / (s^2 + 2 zeta w0 s + w0^2); ``frequency`` w0 / 2 pi [Hz] (0: :data:`IDENTITY`), damping zeta [1]."""
    if frequency == 0.0:
        return Biquad(*IDENTITY)
    k = _check(name, frequency, damping, dt)
    w0 = 2.0 * math.pi * frequency
    return _bilinear(0.0, 0.0, w0 * w0, 1.0, 2.0 * damping * w0, w0 * w0, k)


def band_stop(frequency: float, width: float, depth: float, dt: float, name: str = "band-stop") -> Biquad:
    """Notch at ``frequency`` [Hz] (0: :data:`IDENTITY`): pole damping ``width`` (> 0), zero damping ``depth`` x width.

    ``depth`` [1] is the gain at the notch frequency (0: a full notch).
    """
    if frequency == 0.0:
        return Biquad(*IDENTITY)
    if not width > 0.0:
        raise ValueError(f"{name}: width (pole damping) {width!r} must be positive")
    if not (0.0 <= depth <= 1.0):
        raise ValueError(f"{name}: depth {depth!r} must lie in [0, 1]")
    k = _check(name, frequency, width, dt)
    w0 = 2.0 * math.pi * frequency
    return _bilinear(1.0, 2.0 * depth * width * w0, w0 * w0, 1.0, 2.0 * width * w0, w0 * w0, k)


def lag_coefficient(time_constant: float, dt: float) -> float:
    """1 - exp(-dt / T): the exact step of a first-order lag under a held input (T = 0: 1, no lag)."""
    if time_constant == 0.0:
        return 1.0
    if not (time_constant > 0.0 and math.isfinite(time_constant)):
        raise ValueError(f"lag time constant {time_constant!r} s must be >= 0 and finite")
    return 1.0 - math.exp(-dt / time_constant)
