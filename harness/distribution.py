"""Torque-distribution laws: controller output u [N.m] -> (motorA.torque, motorB.torque).

Each law is a callable ``law(u, direction) -> (T_A, T_B)`` where
``direction`` in {-1, 0, +1} is the sign of the commanded table velocity.

* :class:`SingleMotor` — conventional drive (``drive.mode = 0``): T_A = u.
* :class:`DirectionSplit` — mechanically preloaded double worm drive: motor
  A drives the positive sense, motor B the negative (paper section 1):
  T_A = max(u, 0) + T_hold + d F_drag,  T_B = min(u, 0) - T_hold + d F_drag.
  T_hold = P_w0 a (a = r_wh / i_w) is the torque that holds a worm against
  the back-driving push of its preload force P_w0 — needed when the worm
  does not self-lock, harmless (inside the friction band) when it does.
  F_drag = mu P_w0 r_w / cos(alpha_n) is the sliding friction torque of a
  preloaded worm, applied in the direction of motion to both motors: while
  the worms slide, each worm's mesh force is fixed by its motor torque, so
  without it the trailing chain would shed its preload (docs/model.md,
  "Preload in motion").
* :class:`ElectricalBias` — two motors, no mechanical preload (Gawronski et
  al. 2000): T_A = u/2 + T_b(u), T_B = u/2 - T_b(u); constant T_b, or fading
  T_b(u) = T_b0 max(0, 1 - |u| / u_fade) so both motors share large demands.
"""
from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class SingleMotor:
    """Conventional drive: all of u on motor A."""

    def __call__(self, u: float, direction: int = 0) -> tuple[float, float]:
        return u, 0.0


@dataclass(frozen=True)
class DirectionSplit:
    """Mechanical preload: motor A drives positive, motor B negative, plus holding and drag torques [N.m]."""

    hold_torque: float = 0.0
    drag_torque: float = 0.0

    def __call__(self, u: float, direction: int = 0) -> tuple[float, float]:
        drag = direction * self.drag_torque
        return max(u, 0.0) + self.hold_torque + drag, min(u, 0.0) - self.hold_torque + drag

    @classmethod
    def for_plant(cls, params: dict, worm_preload_force: float) -> "DirectionSplit":
        """Holding and drag torques from the plant parameters and the worm preload force P_w0 [N]."""
        lam = params["worm.leadAngle"]
        a = params["worm.wheelRadius"] / params["worm.ratio"]
        r_w = a / math.tan(lam)
        mu = params["worm.frictionCoefficient"]
        drag = mu * abs(worm_preload_force) * r_w / math.cos(params["worm.normalPressureAngle"])
        return cls(hold_torque=abs(worm_preload_force) * a, drag_torque=drag)


@dataclass(frozen=True)
class ElectricalBias:
    """Two motors with a bias torque T_b0 [N.m]; fading to zero at |u| = fade_torque if given."""

    bias_torque: float
    fade_torque: float | None = None

    def bias(self, u: float) -> float:
        if self.fade_torque is None:
            return self.bias_torque
        return self.bias_torque * max(0.0, 1.0 - abs(u) / self.fade_torque)

    def __call__(self, u: float, direction: int = 0) -> tuple[float, float]:
        tb = self.bias(u)
        return 0.5 * u + tb, 0.5 * u - tb
