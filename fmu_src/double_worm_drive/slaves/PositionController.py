"""FMI 2.0 co-simulation slave: the rotary table's position controller and torque-distribution law.

FMI plumbing around ``double_worm_drive.controller``; its variables are ``double_worm_drive.controller_interface``.  Inputs are the plant's measured angles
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

The FMI plumbing (guarded accessors: a bad value reference or type is an
error log and a refused next step, never an exception; the call sequence;
the sealed state) is the base both slaves share, ``slave_base.GuardedSlave``,
shipped inside each FMU under a name unique to its sources (pythonfmu issue
#228: two FMUs in one host must not share module names).
"""
from __future__ import annotations

import math

from pythonfmu.enums import Fmi2Status

from double_worm_drive.controller_axis import axis_for
from double_worm_drive.controller_interface import INPUTS, OUTPUTS, VARIABLES, defaults
from double_worm_drive.slave_base import GuardedSlave
from double_worm_drive.slave_support import CallSequence


class PositionController(GuardedSlave):
    """Rotary-table position controller: PID or P-PI cascade with a torque law (1 kHz baselines), or the
    industrial servo (controller.kind 2)."""

    author = "double-worm-drive developers"
    description = ("Position controller of the double worm-gear rotary table: quantised encoder feedback, "
                   "discrete PID or P-PI cascade (Tustin) with saturation, anti-windup and the "
                   "torque-distribution law of the drive, or the industrial servo (IPO with jerk filter and "
                   "fine interpolation, feed-forward from the drive's inverse model, speed PI at the servo "
                   "clock, filters, relative-angle loop, per-motor limits)")
    version = "0.2.0"
    license = "MIT"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._values = defaults()
        self._inputs = {v.name: 0.0 for v in INPUTS}
        self._ctrl = None
        self._time = 0.0
        self._out = (0.0,) * len(OUTPUTS)
        self._register_all(VARIABLES)

    def _forget(self):
        self._ctrl = None

    def _get_fmu_state(self):
        state = super()._get_fmu_state()
        state["_fmi_state"] = None if self._calls is None else self._calls.state
        return state

    def _set_fmu_state(self, state):
        if "corrupt" in state:
            self._refuse_state(state["corrupt"])
            return
        state = dict(state)
        sequence = CallSequence(state.pop("_fmi_state", "instantiated"))
        super()._set_fmu_state(state)
        self._calls, self._fault = sequence, None

    # --- variable accessors -------------------------------------------------
    def _result_getter(self, var):
        index = OUTPUTS.index(var)

        def getter():
            if not self._ensure():
                return math.nan
            return self._out[index]
        return getter

    # --- controller (double_worm_drive.controller_axis: what the harness steps too) --------
    def _ensure(self) -> bool:
        if self._ctrl is None and self._error is None:
            try:
                self._ctrl = axis_for(dict(self._values))
            except Exception as exc:  # noqa: BLE001 - nothing may cross the FMI boundary
                self._ctrl, self._error = None, f"invalid parameters: {exc}"
        return self._ctrl is not None

    def _evaluate(self) -> tuple:
        return self._ctrl.step(self._time, self._inputs)

    # --- FMI lifecycle ------------------------------------------------------
    def setup_experiment(self, start_time, stop_time, tolerance):
        if self._in_sequence("fmi2SetupExperiment"):
            self._time = float(start_time or 0.0)

    def exit_initialization_mode(self):
        if not self._in_sequence("fmi2ExitInitializationMode"):
            return
        if not self._ensure():
            self.log(self._error, Fmi2Status.error)
        self._initialized = True
        self._calls.done("fmi2ExitInitializationMode")

    def do_step(self, current_time: float, step_size: float) -> bool:
        refusal = self._calls.refusal("fmi2DoStep") or self._fault
        if refusal is not None:
            self.log(f"doStep at t = {current_time!r} s refused: {refusal}", Fmi2Status.error)
            self._fault = None
            return False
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
            out = self._evaluate()
        except Exception as exc:  # noqa: BLE001
            self.log(f"doStep at t = {current_time!r} s: internal error {exc!r}", Fmi2Status.error)
            return False
        if not all(math.isfinite(x) for x in out):
            # the native controller also restores its state; this slave keeps the outputs of the last step
            self.log(f"doStep at t = {current_time!r} s: the controller computed a non-finite value {out!r}: an "
                     f"input or parameter is beyond its physical range", Fmi2Status.error)
            return False
        self._out = out
        self._time = current_time + step_size
        return True
