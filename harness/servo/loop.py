"""Closed position loop around the plant FMU: reference, encoders, controller, torque distribution.

``run_loop`` drives a :class:`harness.cosim.master.Master` with a callback that, at
every communication point t_k = k h, reads the plant outputs and steps the
controller.  The 1 kHz baselines (a position PID, ``LoopConfig.gains``, or with
``LoopConfig.cascade`` a P position loop around a PI velocity loop, and the
torque-distribution law) are the controller FMU's own axis
(``double_worm_drive.controller_axis``), built from the FMU parameters of the
configuration (:mod:`harness.servo.fmu_parameters`): the harness runs what
PositionController.fmu runs.  The industrial servo runs its compiled C twin
(:mod:`harness.servo.compiled_servo`) or, as the reference path, the Python
specification.  The returned record is the master's structured array with
``reference``, ``measured``, ``u`` and ``load`` columns added.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable

import numpy as np
from double_worm_drive.controller_axis import axis_for
from double_worm_drive.control.industrial import IndustrialServo, ServoSettings
from double_worm_drive.controller_interface import defaults
from numpy.lib import recfunctions as rfn

from harness.servo.encoders import MOTOR_COUNTS, TABLE_COUNTS
from harness.servo.references import Reference

if TYPE_CHECKING:  # the gains' module imports python-control, which the industrial servo never needs
    from harness.servo.controllers import CascadeGains, PIDGains


@dataclass
class LoopConfig:
    """A closed-loop configuration: gains, feedback, limits and torque law."""

    gains: PIDGains
    law: object  #: torque law of the baselines (harness.servo.laws), None for the industrial servo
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
    #: the industrial servo (``double_worm_drive.control.industrial``) at ``step`` = its servo clock;
    #: replaces ``gains``, ``cascade`` and ``law`` (it has its own relative-angle loop and limits)
    servo: ServoSettings | None = None
    #: step the industrial servo with its C twin in a compiled loop (``servo.compiled_servo``); False: the
    #: Python specification through fmpy, the reference path (the same record bit for bit)
    compiled: bool = True
    #: a conventional drive whose backlash compensation is measured at commissioning before it runs
    #: (``harness.experiments.positioning.commission``); False once measured
    commission_backlash: bool = False
    #: the design behind ``servo`` (``harness.servo.industrial_design.design``: margins, crossover, filters)
    design: dict | None = None

    def settings_report(self) -> dict:
        """The controller's settings for a JSON report: the servo's (without its inverse model), or the gains."""
        if self.servo is not None:
            from dataclasses import asdict

            report = asdict(self.servo)
            report["feedforward"] = dict(report["feedforward"])
            if self.servo.torque_limit_a == self.servo.torque_limit_b:
                report["torque_limit"] = self.servo.torque_limit_a  # deprecated alias for one release (CHANGELOG)
            return report
        return dict(vars(self.cascade if self.cascade is not None else self.gains))


def run_loop(master, config: LoopConfig, reference: Reference, stop_time: float,
             load: Callable[[float], float] | None = None, progress=None) -> np.ndarray:
    """Co-simulate the loop; return the record (time, inputs, outputs, reference, measured, u, load).

    ``reference`` is the position loop's set point [rad] and ``reference_speed`` its speed [rad/s]: the
    reference itself for the 1 kHz baselines, the interpolated and symmetrised set point of the
    industrial servo (which samples ``reference`` once per IPO period).
    """
    if config.servo is not None:
        if config.compiled:
            from harness.servo.compiled_servo import CompilerMissing, run_compiled

            try:
                return run_compiled(master, config, reference, stop_time, load, progress)
            except CompilerMissing as exc:
                _warn_once(f"warning: the industrial servo steps in Python (about 10 times slower): {exc}")
        return _run_industrial(master, config, reference, stop_time, load, progress)
    if config.delay not in (0, 1):
        raise ValueError(f"delay must be 0 or 1 samples, not {config.delay!r}")
    from harness.servo.fmu_parameters import parameters

    axis = axis_for({**defaults(), **parameters(config)})
    extra = {"reference": [], "reference_speed": [], "measured": [], "u": [], "load": []}
    pending = [(0.0, 0.0)]
    feed = {"reference.angle": 0.0, "reference.speed": 0.0}

    def inputs(t, y):
        ref, v_ref = reference(t)
        feed["reference.angle"], feed["reference.speed"] = ref, v_ref
        for name in ("motorA.angle", "motorB.angle", "table.angle"):
            feed[name] = y[name]
        ta, tb, u, ref, error = axis.step(t, feed)
        if config.delay:
            (ta, tb), pending[0] = pending[0], (ta, tb)
        tl = load(t) if load is not None else 0.0
        for key, val in (("reference", ref), ("reference_speed", v_ref), ("measured", ref - error), ("u", u),
                         ("load", tl)):
            extra[key].append(val)
        return {"motorA.torque": ta, "motorB.torque": tb, "table.loadTorque": tl}

    data = master.run(stop_time, config.step, inputs, parameters=config.plant, progress=progress)
    return rfn.append_fields(data, list(extra), [np.array(v) for v in extra.values()], usemask=False)


_WARNED: set = set()


def _warn_once(text: str) -> None:
    if text not in _WARNED:
        _WARNED.add(text)
        import sys

        sys.stderr.write(text + "\n")


def _run_industrial(master, config: LoopConfig, reference: Reference, stop_time: float, load, progress) -> np.ndarray:
    """:func:`run_loop` with the Python industrial servo stepped once per communication step (the servo clock).

    The reference path of ``harness.servo.compiled_servo.run_compiled``: fmpy's master and the
    specification, one Python call per servo clock.
    """
    settings = config.servo
    if abs(config.step - settings.servo_clock) > 1e-12 * settings.servo_clock:
        raise ValueError(f"the communication step {config.step!r} s must be the servo clock "
                         f"{settings.servo_clock!r} s")
    servo = IndustrialServo(settings)
    ipo = settings.ipo_cycles
    extra = {"reference": [], "reference_speed": [], "measured": [], "u": [], "load": []}
    state = {"k": 0, "set_point": (0.0, 0.0), "pending": (0.0, 0.0)}

    def inputs(t, y):
        k = state["k"]
        if k % ipo == 0:
            state["set_point"] = reference(t)
        angle, speed = state["set_point"]
        ta, tb = servo.step(angle, speed, y["motorA.angle"], y["motorB.angle"], y["table.angle"])
        (ta, tb), state["pending"] = state["pending"], (ta, tb)  # one clock of computation delay
        state["k"] = k + 1
        tl = load(t) if load is not None else 0.0
        for key, val in (("reference", servo.reference), ("reference_speed", servo.speed_reference),
                         ("measured", servo.reference - servo.error), ("u", ta + tb), ("load", tl)):
            extra[key].append(val)
        return {"motorA.torque": ta, "motorB.torque": tb, "table.loadTorque": tl}

    data = master.run(stop_time, config.step, inputs, parameters=config.plant, progress=progress)
    return rfn.append_fields(data, list(extra), [np.array(v) for v in extra.values()], usemask=False)
