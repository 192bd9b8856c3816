"""Torque-distribution laws of the 1 kHz baselines: controller output u [N.m] -> (motorA.torque, motorB.torque).

Each law here is a parameter set with its design from the plant (``for_plant``);
its stepping is the specification's ``double_worm_drive.controller.Law``, which the
controller FMU runs and the harness steps through the FMU's parameters
(:mod:`harness.servo.fmu_parameters`).  ``direction`` in [-1, +1] below is the
sign of the commanded table velocity (faded near standstill if the loop asks for
it, see ``LoopConfig.ff_fade_speed``).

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
  This law suits worms that do *not* self-lock.  A self-locking trailing worm
  cannot be back-driven and its breakaway (at mu_s) exceeds the drag, so the
  table does not move under it (docs/model.md).
* :class:`SynchronizedPair` — mechanically preloaded drive with self-locking
  worms: T_A = u/2 + D + T_hold + d F_drag, T_B = u/2 - D - T_hold + d F_drag,
  where D comes from a second PID that holds the relative motor angle
  (phi_A - phi_B)/N at its assembly value.  Holding the relative angle holds
  the worms' relative axial and angular position, which is what keeps the
  mechanical preload while the worms slide.  T_hold and F_drag (as in
  DirectionSplit) are optional friction feed-forward: in steady sliding the
  leading worm needs P_w0 r_w (tan l + mu') and the trailing one
  P_w0 r_w (mu' - tan l), i.e. a common F_drag = mu' P_w0 r_w in the direction
  of motion and a constant difference T_hold = P_w0 r_w tan l.
* :class:`ElectricalBias` — two motors, no mechanical preload (Gawronski et
  al. 2000): T_A = u/2 + T_b(u), T_B = u/2 - T_b(u); constant T_b, or fading
  T_b(u) = T_b0 max(0, 1 - |u| / u_fade) so both motors share large demands.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from double_worm_drive.elements import worm_lead, worm_pitch_radius

from harness.servo.controllers import PIDGains
from harness.servo.encoders import MOTOR_COUNTS


@dataclass(frozen=True)
class SingleMotor:
    """Conventional drive: all of u on motor A."""


@dataclass(frozen=True)
class DirectionSplit:
    """Mechanical preload: motor A drives positive, motor B negative, plus holding and drag torques [N.m]."""

    hold_torque: float = 0.0
    drag_torque: float = 0.0

    @classmethod
    def for_plant(cls, params: dict, worm_preload_force: float) -> "DirectionSplit":
        """Holding and drag torques from the plant parameters and the worm preload force P_w0 [N]."""
        a = worm_lead(params["worm.wheelRadius"], params["worm.ratio"])
        r_w = worm_pitch_radius(params["worm.wheelRadius"], params["worm.ratio"], params["worm.leadAngle"])
        mu = params["worm.frictionCoefficient"]
        drag = mu * abs(worm_preload_force) * r_w / math.cos(params["worm.normalPressureAngle"])
        return cls(hold_torque=abs(worm_preload_force) * a, drag_torque=drag)


@dataclass(frozen=True)
class ElectricalBias:
    """Two motors with a bias torque T_b0 [N.m]; fading to zero at |u| = fade_torque if given."""

    bias_torque: float
    fade_torque: float | None = None


@dataclass(frozen=True)
class SynchronizedPair:
    """Common torque u/2 on both motors plus a differential torque that holds their relative angle.

    ``gains`` act on the relative angle referred to the table, (phi_A - phi_B) / N
    [rad], measured by the quantised motor encoders; ``offset`` is its
    assembly value (0 for the model's assembly state).
    """

    gains: PIDGains
    total_ratio: float
    dt: float = 1e-3
    torque_limit: float = 20.0
    offset: float = 0.0
    motor_counts: int = MOTOR_COUNTS
    hold_torque: float = 0.0
    drag_torque: float = 0.0

    @classmethod
    def for_plant(cls, motor_inertia: float, total_ratio: float, bandwidth: float = 200.0,
                  dt: float = 1e-3, torque_limit: float = 20.0, feed_forward: DirectionSplit | None = None
                  ) -> "SynchronizedPair":
        """PID of the differential loop from the motor inertia [kg.m2] for ``bandwidth`` [rad/s].

        The differential mode moves the two motor inertias against the stiff
        closed chain loop, so a plain inertia design suffices:
        Kp = 2 J w^2 N, Kd = 4 J w N, Ki = Kp w / 10 (per rad of table-referred angle).
        ``feed_forward`` (a :class:`DirectionSplit` from the plant) supplies the
        holding and drag torques.
        """
        j, w, n = motor_inertia, bandwidth, total_ratio
        ff = feed_forward or DirectionSplit()
        return cls(PIDGains(kp=2 * j * w * w * n, ki=2 * j * w ** 3 * n / 10, kd=4 * j * w * n, tf=1 / (10 * w)),
                   total_ratio, dt, torque_limit, hold_torque=ff.hold_torque, drag_torque=ff.drag_torque)
