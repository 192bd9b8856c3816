"""FMI 2.0 co-simulation slave: the rotary table's position controller and torque-distribution law.

FMI plumbing around ``posctrl_core``.  Inputs are the plant's measured angles
(and optionally a reference); outputs are the two motor torques.  The
controller samples its inputs at the start of each step, t_k, and publishes
the torques it computes at the end, t_{k+1}: a digital servo with one
sample of computation delay.  The outputs therefore do not depend on the
current inputs (no direct feedthrough, declared in the modelDescription),
so Jacobi and Gauss-Seidel masters give the same loop, and it equals the
harness loop run with ``LoopConfig.delay = 1`` (docs/using-the-fmu.md).
Before the first step the torques are 0.

As in the plant FMU, no Python exception crosses the FMI boundary (pythonfmu
0.7 double-frees the slave after one): invalid parameters log an error at
exitInitializationMode and every doStep is then refused with fmi2Discard;
non-finite inputs refuse the step with a message naming the input and time.

The parameter/input accessors repeat the plant slave's few lines on purpose:
a helper module shared by both FMUs would be imported under one name into a
host that loads both, and pythonfmu FMUs must not share module names
(pythonfmu issue #228).
"""
from __future__ import annotations

import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Initial, Fmi2Status

from posctrl_core import PID, Controller, Law, direction_of, quantize, reference

#: (name, kind, unit, default, (low, high) or choices, description)
PARAMETERS = (
    ("controller.kind", "Integer", "1", 0, (0, 1), "0: position PID; 1: P position loop around a PI velocity loop"),
    ("controller.sampleTime", "Real", "s", 1e-3, (0.0, None), "Sample time T of the discretisation; must equal the communication step"),
    ("controller.torqueLimit", "Real", "N.m", 20.0, (0.0, None), "Saturation of the total torque demand u"),
    ("controller.antiwindup", "Integer", "1", 0, (0, 1), "0: clamping (conditional integration); 1: back-calculation"),
    ("pid.kp", "Real", "N.m/rad", 0.0, (0.0, None), "PID proportional gain (kind 0), per rad of table-angle error"),
    ("pid.ki", "Real", "N.m/(rad.s)", 0.0, (0.0, None), "PID integral gain (kind 0)"),
    ("pid.kd", "Real", "N.m.s/rad", 0.0, (0.0, None), "PID derivative gain (kind 0)"),
    ("pid.tf", "Real", "s", 1e-3, (0.0, None), "PID derivative filter time constant (kind 0)"),
    ("pid.kff", "Real", "N.m.s/rad", 0.0, (0.0, None), "Velocity feed-forward gain on the reference speed (kind 0)"),
    ("cascade.kv", "Real", "1/s", 0.0, (0.0, None), "Position-loop gain Kv (kind 1)"),
    ("cascade.kpv", "Real", "N.m.s/rad", 0.0, (0.0, None), "Velocity-loop proportional gain (kind 1), per rad/s at the table"),
    ("cascade.kiv", "Real", "N.m/rad", 0.0, (0.0, None), "Velocity-loop integral gain (kind 1)"),
    ("feedback.loop", "Integer", "1", 0, (0, 1), "0: semi-closed (motor encoder / total ratio); 1: fully closed (table encoder)"),
    ("feedback.motors", "Integer", "1", 1, (1, 2), "Motor encoders used: 1 motor A, 2 the mean of A and B"),
    ("drive.totalRatio", "Real", "1", 240.0, (0.0, None), "Motor angle per table angle N"),
    ("encoder.motorCounts", "Integer", "1", 2 ** 20, (1, None), "Motor encoder counts per revolution"),
    ("encoder.tableCounts", "Integer", "1", 2 ** 26, (1, None), "Table encoder counts per revolution"),
    ("law.kind", "Integer", "1", 0, (0, 3), "0 single motor; 1 direction split; 2 electrical bias; 3 synchronised pair"),
    ("law.holdTorque", "Real", "N.m", 0.0, (0.0, None), "Holding torque of laws 1 and 3"),
    ("law.dragTorque", "Real", "N.m", 0.0, (0.0, None), "Friction feed-forward in the direction of motion (laws 1 and 3)"),
    ("law.biasTorque", "Real", "N.m", 0.0, (0.0, None), "Electrical bias T_b0 (law 2)"),
    ("law.fadeTorque", "Real", "N.m", 0.0, (0.0, None), "Bias fades to 0 at |u| = this (law 2; 0: constant bias)"),
    ("law.fadeSpeed", "Real", "rad/s", 0.0, (0.0, None), "Direction signal fades linearly below this reference speed (0: sign)"),
    ("sync.kp", "Real", "N.m/rad", 0.0, (0.0, None), "Relative-angle PID of law 3, per rad of (phi_A - phi_B)/N"),
    ("sync.ki", "Real", "N.m/(rad.s)", 0.0, (0.0, None), "Relative-angle PID integral gain (law 3)"),
    ("sync.kd", "Real", "N.m.s/rad", 0.0, (0.0, None), "Relative-angle PID derivative gain (law 3)"),
    ("sync.tf", "Real", "s", 1e-3, (0.0, None), "Relative-angle PID derivative filter (law 3)"),
    ("reference.source", "Integer", "1", 0, (0, 2), "0: reference inputs; 1: built-in sine; 2: built-in step"),
    ("reference.amplitude", "Real", "rad", 0.0, (None, None), "Amplitude of the built-in sine or step"),
    ("reference.frequency", "Real", "Hz", 0.5, (0.0, None), "Frequency of the built-in sine"),
    ("reference.startTime", "Real", "s", 0.0, (None, None), "Start of the built-in sine or step"),
)
STRICT_POSITIVE = {"controller.sampleTime", "controller.torqueLimit", "drive.totalRatio", "pid.tf", "sync.tf"}
INPUTS = (("motorA.angle", "rad", "Motor A angle (plant output)"), ("motorB.angle", "rad", "Motor B angle (plant output)"),
          ("table.angle", "rad", "Table angle (plant output)"),
          ("reference.angle", "rad", "Table angle set point (reference.source 0)"),
          ("reference.speed", "rad/s", "Table speed set point (reference.source 0)"))
OUTPUTS = (("motorA.torque", "N.m", "Motor A torque command"), ("motorB.torque", "N.m", "Motor B torque command"),
           ("controller.u", "N.m", "Total torque demand after saturation"),
           ("controller.reference", "rad", "Table angle set point in use"),
           ("controller.error", "rad", "Set point minus measured table angle"))


def validate(values: dict) -> None:
    """Raise ValueError naming the first parameter outside its range."""
    for name, kind, unit, _default, rng, _desc in PARAMETERS:
        v = values[name]
        if kind == "Integer":
            lo, hi = rng
            if v != int(v) or (lo is not None and v < lo) or (hi is not None and v > hi):
                raise ValueError(f"parameter {name} = {v!r} out of range; allowed: integers "
                                 f"{lo if lo is not None else '-inf'} ... {hi if hi is not None else 'inf'}")
        else:
            lo, hi = rng
            bad = not math.isfinite(v) or (lo is not None and (v <= lo if name in STRICT_POSITIVE else v < lo)) \
                or (hi is not None and v > hi)
            if bad:
                allowed = "> 0" if name in STRICT_POSITIVE else (f">= {lo}" if lo is not None else "finite")
                raise ValueError(f"parameter {name} = {v!r} [{unit}] out of range; allowed: {allowed}")


class PositionController(Fmi2Slave):
    """Rotary-table position controller: PID or P-PI cascade, encoders, torque-distribution law."""

    author = "double-worm-drive developers"
    description = ("Position controller of the double worm-gear rotary table: quantised encoder feedback, "
                   "discrete PID or P-PI cascade (Tustin) with saturation and anti-windup, and the "
                   "torque-distribution law of the drive")
    version = "0.1.0"
    license = "MIT"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._values = {p[0]: p[3] for p in PARAMETERS}
        self._inputs = {name: 0.0 for name, _u, _d in INPUTS}
        self._ctrl = None
        self._law = None
        self._error = None
        self._initialized = False
        self._time = 0.0
        self._out = (0.0,) * len(OUTPUTS)
        for name, kind, unit, default, rng, desc in PARAMETERS:
            cls = Integer if kind == "Integer" else Real
            self.register_variable(cls(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                                       description=f"[{unit}] {desc}", getter=self._param_getter(name),
                                       setter=self._param_setter(name)))
        for name, unit, desc in INPUTS:
            self.register_variable(Real(name, causality=Fmi2Causality.input, variability=Fmi2Variability.continuous,
                                        description=f"[{unit}] {desc}", getter=self._input_getter(name),
                                        setter=self._input_setter(name)))
        for index, (name, unit, desc) in enumerate(OUTPUTS):
            self.register_variable(Real(name, causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                                        initial=Fmi2Initial.calculated, description=f"[{unit}] {desc}",
                                        getter=self._output_getter(index)))

    # --- variable accessors -------------------------------------------------
    def _param_getter(self, name):
        return lambda: self._values[name]

    def _param_setter(self, name):
        def setter(value):
            if self._initialized:
                self.log(f"parameter {name} cannot be changed after initialization; {value!r} ignored",
                         Fmi2Status.error)
                return
            self._values[name] = value
            self._ctrl = None
            self._error = None
        return setter

    def _input_getter(self, name):
        return lambda: self._inputs[name]

    def _input_setter(self, name):
        def setter(value):
            self._inputs[name] = value
        return setter

    def _output_getter(self, index):
        def getter():
            if not self._ensure():
                return math.nan
            return self._out[index]
        return getter

    # --- controller ---------------------------------------------------------
    def _ensure(self) -> bool:
        if self._ctrl is None and self._error is None:
            try:
                v = self._values
                validate(v)
                dt, umax, aw = v["controller.sampleTime"], v["controller.torqueLimit"], int(v["controller.antiwindup"])
                if int(v["controller.kind"]) == 0:
                    pid = PID(v["pid.kp"], v["pid.ki"], v["pid.kd"], v["pid.tf"], dt, umax, aw, v["pid.kff"])
                    self._ctrl = Controller(0, pid)
                else:
                    pid = PID(v["cascade.kpv"], v["cascade.kiv"], 0.0, 1e-3, dt, umax, aw)
                    self._ctrl = Controller(1, pid, v["cascade.kv"])
                sync = PID(v["sync.kp"], v["sync.ki"], v["sync.kd"], v["sync.tf"], dt, umax)
                self._law = Law(int(v["law.kind"]), v["law.holdTorque"], v["law.dragTorque"], v["law.biasTorque"],
                                v["law.fadeTorque"], sync, v["drive.totalRatio"], int(v["encoder.motorCounts"]))
            except Exception as exc:  # noqa: BLE001 - nothing may cross the FMI boundary
                self._ctrl, self._error = None, f"invalid parameters: {exc}"
        return self._ctrl is not None

    def _evaluate(self) -> tuple:
        v, y = self._values, self._inputs
        n, counts = v["drive.totalRatio"], int(v["encoder.motorCounts"])
        motor = quantize(y["motorA.angle"], counts)
        if int(v["feedback.motors"]) == 2:
            motor = 0.5 * (motor + quantize(y["motorB.angle"], counts))
        motor /= n
        measured = motor if int(v["feedback.loop"]) == 0 else quantize(y["table.angle"], int(v["encoder.tableCounts"]))
        ref, v_ref = reference(int(v["reference.source"]), self._time, y["reference.angle"], y["reference.speed"],
                               v["reference.amplitude"], v["reference.frequency"], v["reference.startTime"])
        e = ref - measured
        direction = direction_of(v_ref, v["law.fadeSpeed"])
        u = self._ctrl.update(e, v_ref, motor)
        ta, tb = self._law.update(u, direction, y["motorA.angle"], y["motorB.angle"])
        return ta, tb, u, ref, e

    # --- FMI lifecycle ------------------------------------------------------
    def setup_experiment(self, start_time, stop_time, tolerance):
        self._time = float(start_time or 0.0)

    def exit_initialization_mode(self):
        if not self._ensure():
            self.log(self._error, Fmi2Status.error)
        self._initialized = True

    def do_step(self, current_time: float, step_size: float) -> bool:
        if not self._ensure():
            self.log(f"doStep at t = {current_time!r} s refused: {self._error}", Fmi2Status.error)
            return False
        dt = self._values["controller.sampleTime"]
        if not abs(step_size - dt) <= 1e-9 * dt:
            self.log(f"doStep at t = {current_time!r} s: communication step {step_size!r} s differs from "
                     f"controller.sampleTime = {dt!r} s (the controller is discretised at its sample time)",
                     Fmi2Status.error)
            return False
        for name, value in self._inputs.items():
            if not math.isfinite(value):
                self.log(f"doStep at t = {current_time!r} s: input {name} = {value!r} is not finite",
                         Fmi2Status.error)
                return False
        try:
            self._time = current_time
            self._out = self._evaluate()
            self._time = current_time + step_size
        except Exception as exc:  # noqa: BLE001
            self.log(f"doStep at t = {current_time!r} s: internal error {exc!r}", Fmi2Status.error)
            return False
        return True
