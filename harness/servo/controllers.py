"""Gains of the 1 kHz baseline controllers, as the python-control design gives them.

    C(s) = Kp + Ki / s + Kd s / (T_f s + 1)        [N.m per rad of table-angle error]

:class:`PIDGains` (position PID, the semi-closed baseline ``--controller pid``) and
:class:`CascadeGains` (P position loop around a PI velocity loop on the motor encoder,
``--controller cascade``):

    v_cmd = Kv (theta_ref - theta_meas) + v_ref          [rad/s at the table]
    u     = Kp_v (v_cmd - v_meas) + Ki_v int(v_cmd - v_meas) dt   [N.m]

They are data: the stepping is the specification's ``double_worm_drive.controller``
(Tustin difference equations with saturation and anti-windup), which the controller FMU
runs and the harness steps through the FMU's parameters (:mod:`harness.servo.fmu_parameters`).
``tests/harness/servo/test_controllers.py`` checks that stepping against python-control's
``forced_response`` of ``c2d(C, dt, "tustin")``.
"""
from __future__ import annotations

from dataclasses import dataclass

import control as ct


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


@dataclass(frozen=True)
class CascadeGains:
    """Position gain kv [1/s]; velocity PI kp_v [N.m.s/rad], ki_v [N.m/rad] (table-referred speed)."""

    kv: float
    kp_v: float
    ki_v: float = 0.0

    @property
    def velocity_pi(self) -> PIDGains:
        return PIDGains(kp=self.kp_v, ki=self.ki_v)
