"""FMI 2.0 co-simulation slave of the double worm-gear anti-backlash drive.

Thin FMI plumbing: it maps FMI variables onto :class:`DriveModel` and turns
bad input into FMI error statuses with a log message.  The physics lives in
the ``wormdrive_*`` modules shipped as resources (imported by plain name).

Error statuses (pythonfmu 0.7 maps them this way; see docs/using-the-fmu.md):

* an invalid parameter: ``fmi2ExitInitializationMode`` returns fmi2Fatal
  after an error log naming the parameter, its value and the allowed range;
* a non-finite input, a non-positive step or a diverging state:
  ``fmi2DoStep`` returns fmi2Discard after an error log naming the cause and
  the time; the state stays at the start of the failed step.
"""
from __future__ import annotations

import math

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Initial, Fmi2Status

from wormdrive_interface import CALCULATED, INPUTS, OUTPUTS, calculated_values
from wormdrive_model import DivergenceError, DriveModel
from wormdrive_params import PARAMETERS, defaults

_TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}


class DoubleWormDrive(Fmi2Slave):
    """Double worm-gear anti-backlash rotary-table drive (drive.mode 1) or its single-worm baseline (0)."""

    author = "double-worm-drive developers"
    description = ("Double worm-gear anti-backlash rotary-table drive: two worm chains preloaded "
                   "against one table gear; lumped torsional model with mesh stiffness variation, "
                   "STE, backlash, worm friction and preload")
    version = "0.1.0"
    license = "MIT"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._values = defaults()
        self._inputs = {s.name: 0.0 for s in INPUTS}
        self._model: DriveModel | None = None
        self._outputs: dict = {}
        self._calculated: dict = {}
        self._initialized = False
        for spec in PARAMETERS:
            self.register_variable(_TYPES[spec.kind](
                spec.name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                description=f"[{spec.unit or '1'}] {spec.description} Range {spec.range_text()}.",
                getter=self._param_getter(spec.name), setter=self._param_setter(spec.name)))
        for sig in INPUTS:
            self.register_variable(Real(
                sig.name, causality=Fmi2Causality.input, variability=Fmi2Variability.continuous,
                description=sig.description, getter=self._input_getter(sig.name),
                setter=self._input_setter(sig.name)))
        for sig in OUTPUTS:
            self.register_variable(_TYPES[sig.kind](
                sig.name, causality=Fmi2Causality.output,
                variability=Fmi2Variability.continuous if sig.kind == "Real" else Fmi2Variability.discrete,
                initial=Fmi2Initial.calculated, description=sig.description,
                getter=self._output_getter(sig.name)))
        for sig in CALCULATED:
            self.register_variable(_TYPES[sig.kind](
                sig.name, causality=Fmi2Causality.calculatedParameter, variability=Fmi2Variability.fixed,
                initial=Fmi2Initial.calculated, description=sig.description,
                getter=self._calculated_getter(sig.name)))

    # --- variable accessors -------------------------------------------------
    def _param_getter(self, name):
        return lambda: self._values[name]

    def _param_setter(self, name):
        def setter(value):
            if self._initialized:
                self._fail(f"parameter {name} cannot be changed after initialization")
            self._values[name] = value
            self._model = None
        return setter

    def _input_getter(self, name):
        return lambda: self._inputs[name]

    def _input_setter(self, name):
        def setter(value):
            self._inputs[name] = value
        return setter

    def _output_getter(self, name):
        def getter():
            self._ensure_model()
            return self._outputs[name]
        return getter

    def _calculated_getter(self, name):
        def getter():
            self._ensure_model()
            return self._calculated[name]
        return getter

    # --- helpers ------------------------------------------------------------
    def _fail(self, message: str):
        self.log(message, Fmi2Status.error)
        raise ValueError(message)

    def _ensure_model(self) -> DriveModel:
        if self._model is None:
            try:
                self._model = DriveModel(self._values)
            except ValueError as exc:
                self._fail(f"invalid parameters: {exc}")
            self._outputs = self._model.outputs()
            self._calculated = calculated_values(self._model)
        return self._model

    # --- FMI lifecycle ------------------------------------------------------
    def exit_initialization_mode(self):
        self._ensure_model()
        self._initialized = True

    def do_step(self, current_time: float, step_size: float) -> bool:
        model = self._ensure_model()
        try:
            for name, value in self._inputs.items():
                if not math.isfinite(value):
                    raise ValueError(f"input {name} = {value!r} is not finite at t = {current_time!r} s")
            model.set_inputs(self._inputs["motorA.torque"], self._inputs["motorB.torque"],
                             self._inputs["table.loadTorque"])
            model.advance(step_size)
        except (ValueError, DivergenceError) as exc:
            self.log(f"doStep at t = {current_time!r} s, step {step_size!r} s: {exc}", Fmi2Status.error)
            return False
        self._outputs = model.outputs()
        return True

    # --- FMU state ----------------------------------------------------------
    def _get_fmu_state(self):
        model = self._ensure_model()
        return {"values": dict(self._values), "inputs": dict(self._inputs),
                "initialized": self._initialized, "model": model.get_state()}

    def _set_fmu_state(self, state):
        self._values = dict(state["values"])
        self._inputs = dict(state["inputs"])
        self._model = None
        model = self._ensure_model()
        model.set_state(state["model"])
        self._initialized = bool(state["initialized"])
        self._outputs = model.outputs()
