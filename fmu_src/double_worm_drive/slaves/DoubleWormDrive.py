"""FMI 2.0 co-simulation slave of the double worm-gear anti-backlash drive.

Thin FMI plumbing: it maps FMI variables onto :class:`DriveModel` and turns
bad input into FMI error statuses with a log message.  The physics lives in
the ``double_worm_drive`` package shipped in resources/ under a name unique to
its content (the build rewrites the imports below).

Errors never raise a Python exception across the FMI boundary: pythonfmu
0.7 turns one into fmi2Fatal and then releases the slave's Python objects
twice (``handle_py_exception`` calls ``cleanPyObject`` and so does the
destructor), which corrupts the host process.  pythonfmu 0.7 has no way for
Python code to return fmi2Error from a get, set or state call, so the slave's
base, ``slave_base.GuardedSlave`` (shared with the controller slave), replaces
pythonfmu's accessors (which raise on an unknown value reference or a wrong
type) and never raises (docs/using-the-fmu.md):

* an unknown value reference, a get or set of the wrong type, or a corrupt
  serialized state: an error log naming the cause; the call itself returns
  fmi2OK (NaN, 0, false or "" for a bad get, nothing changed for a bad set),
  and the next ``fmi2DoStep`` is refused with fmi2Discard repeating the cause,
  so the error cannot pass unnoticed;

* an invalid parameter: ``fmi2ExitInitializationMode`` logs an error naming
  the parameter, its value and the allowed range; outputs then read NaN and
  every ``fmi2DoStep`` returns fmi2Discard repeating that message;
* a non-finite input, a non-positive step or a diverging state:
  ``fmi2DoStep`` returns fmi2Discard after an error log naming the cause and
  the time; the state stays at the start of the failed step;
* setting a parameter after initialization: an error log; the value is ignored;
* a call out of the FMI 2.0 order (a doStep before initialization, a second
  enterInitializationMode, ...): an error log naming the call and the state,
  nothing changes, and the next doStep is refused (``slave_support.CallSequence``;
  a get or a set out of order only logs: some hosts read every variable at once);
* an empty instance name: every doStep is refused (pythonfmu passes neither the
  GUID nor the FMU type to the slave, so those cannot be checked here);
* a serialized state is sealed with a format version and a CRC-32
  (``slave_support.seal_state``); a damaged or foreign blob is refused when set.

Host text in a log message has every '%' doubled (pythonfmu passes the
message to the host's logger as a printf format).
"""
from __future__ import annotations

import math

from pythonfmu import Fmi2Causality, Integer, Real
from pythonfmu.enums import Fmi2Status

from double_worm_drive.signals import INPUTS, VARIABLES, calculated_values
from double_worm_drive.model import DivergenceError, DriveModel
from double_worm_drive.parameters import defaults, value_text
from double_worm_drive.slave_base import GuardedSlave
from double_worm_drive.slave_support import INSTANTIATED, TERMINATED, CallSequence


class DoubleWormDrive(GuardedSlave):
    """Double worm-gear anti-backlash rotary-table drive (drive.mode 1) or its single-worm baseline (0)."""

    author = "double-worm-drive developers"
    description = ("Double worm-gear anti-backlash rotary-table drive: two worm chains preloaded "
                   "against one table gear; lumped torsional model with mesh stiffness variation, "
                   "STE, backlash, worm friction and preload")
    version = "0.2.0"
    license = "MIT"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._values = defaults()
        self._inputs = {s.name: 0.0 for s in INPUTS}
        self._model: DriveModel | None = None
        self._outputs: dict = {}
        self._calculated: dict = {}
        #: why this instance refuses every step (an instantiation pythonfmu accepted but FMI does not)
        self._refused = None if kwargs.get("instance_name") else (
            "fmi2Instantiate: the instance name is empty; every doStep of this instance is refused")
        self._register_all(VARIABLES)
        self._output_names = {var.value_reference: var.name for var in self.vars.values()
                              if isinstance(var, Real) and var.causality == Fmi2Causality.output}
        self._contact_names = {var.value_reference: var.name for var in self.vars.values()
                               if isinstance(var, Integer) and var.causality == Fmi2Causality.output}

    def _forget(self):
        self._model = None

    def get_real(self, vrs):
        return self._last_outputs(vrs, self._output_names, "Real")

    def get_integer(self, vrs):
        return self._last_outputs(vrs, self._contact_names, "Integer")

    def _last_outputs(self, vrs, names: dict, kind: str):
        """The hot path of a get: the outputs of the last step, one dict lookup each; else the guarded get."""
        out, calls = self._outputs, self._calls
        if calls is None or calls.state is not INSTANTIATED:
            try:
                return [out[names[vr]] for vr in vrs]
            except KeyError:
                pass
        return self._get(vrs, kind)

    # --- variable accessors -------------------------------------------------
    def _result_getter(self, var):
        name, missing = var.name, (math.nan if var.kind == "Real" else 0 if var.causality == "output" else False)

        def getter():
            if self._ensure_model() is None:
                return missing
            return (self._outputs if var.causality == "output" else self._calculated)[name]
        return getter

    # --- helpers ------------------------------------------------------------
    def _ensure_model(self) -> DriveModel | None:
        """The model for the current parameters, or None (reason in ``self._error``)."""
        if self._model is None and self._error is None:
            try:
                model = DriveModel(self._values)
                self._outputs = model.outputs()
                self._calculated = calculated_values(model)
                self._model = model
            except Exception as exc:  # noqa: BLE001 - nothing may cross the FMI boundary
                self._error = f"invalid parameters: {exc}"
            else:
                if model.kernel_note:
                    self.log(f"solver.kernel = 'auto': stepping with the Python kernel, because "
                             f"{model.kernel_note}", Fmi2Status.warning)
        return self._model

    # --- FMI lifecycle ------------------------------------------------------
    def setup_experiment(self, start_time, stop_time, tolerance):
        self._in_sequence("fmi2SetupExperiment")

    def exit_initialization_mode(self):
        if not self._in_sequence("fmi2ExitInitializationMode"):
            return
        if self._ensure_model() is None:
            self.log(self._error, Fmi2Status.error)
        self._initialized = True
        self._calls.done("fmi2ExitInitializationMode")

    def do_step(self, current_time: float, step_size: float) -> bool:
        refusal = self._refused or self._calls.refusal("fmi2DoStep")
        if refusal is not None:
            self.log(f"doStep at t = {value_text(current_time)} s refused: {refusal}", Fmi2Status.error)
            return False
        if self._fault is not None:
            self.log(f"doStep at t = {value_text(current_time)} s refused after an illegal call: {self._fault}",
                     Fmi2Status.error)
            self._fault = None
            return False
        model = self._ensure_model()
        if model is None:
            self.log(f"doStep at t = {value_text(current_time)} s refused: {self._error}", Fmi2Status.error)
            return False
        try:
            inputs = self._inputs
            model.set_inputs(inputs["motorA.torque"], inputs["motorB.torque"], inputs["table.loadTorque"])
            model.advance(step_size)
            self._outputs = model.outputs()
        except (ValueError, DivergenceError) as exc:
            self.log(f"doStep at t = {value_text(current_time)} s, step {value_text(step_size)} s: {exc}",
                     Fmi2Status.error)
            return False
        except Exception as exc:  # noqa: BLE001 - a bug must not crash the host either
            self.log(f"doStep at t = {value_text(current_time)} s: internal error {exc!r}", Fmi2Status.error)
            return False
        return True

    # --- FMU state ----------------------------------------------------------
    def _get_fmu_state(self):
        model = self._ensure_model()
        return {"values": dict(self._values), "inputs": dict(self._inputs), "sequence": self._calls.state,
                "initialized": self._initialized, "model": None if model is None else model.get_state()}

    def _set_fmu_state(self, state):
        try:
            if "corrupt" in state:
                raise ValueError(state["corrupt"])
            values, inputs = dict(state["values"]), dict(state["inputs"])
            sequence = CallSequence(state["sequence"])
            if sequence.state not in (INSTANTIATED, "initializationMode", "stepComplete", TERMINATED):
                raise ValueError(f"unknown FMI state {sequence.state!r}")
            if set(inputs) != set(self._inputs) or set(values) != set(self._values):
                raise ValueError("the variables are not this FMU's")
            model = DriveModel(values)
            if state["model"] is not None:
                model.set_state(state["model"])
            outputs, calculated = model.outputs(), calculated_values(model)
        except Exception as exc:  # noqa: BLE001 - nothing may cross the FMI boundary
            self._refuse_state(str(exc))
            return
        self._values, self._inputs, self._model, self._error = values, inputs, model, None
        self._outputs, self._calculated = outputs, calculated
        self._initialized = bool(state["initialized"])
        self._calls = sequence
        self._fault = None  # the instance is now exactly as it was when the state was taken
