"""The one base of the two pythonfmu slaves: guarded accessors, the FMI call sequence, logging and sealed state.

Shipped inside both FMUs (as ``double_worm_drive_<tag>.slave_base``, a name
unique to the FMU's sources, so two FMUs in one host never share it).  It
imports pythonfmu, which each FMU ships in ``resources/``; the plumbing
without pythonfmu (the call sequence, the log text, the sealed state) is
:mod:`.slave_support`, tested on its own.

No Python exception may cross the FMI boundary: pythonfmu 0.7 turns one into
fmi2Fatal and then releases the slave's Python objects twice, which corrupts
the host process.  pythonfmu's own accessors raise on an unknown value
reference or a wrong type, so :class:`GuardedSlave` replaces them: a bad
value reference or type gets an error log naming the call, the value
reference and what it is; a get answers NaN, 0, false or "", a set changes
nothing; and the next ``fmi2DoStep`` is refused with fmi2Discard repeating the
cause (pythonfmu 0.7 returns fmi2OK from every get or set that does not raise,
so the refused step is the error status the host sees).
"""
from __future__ import annotations

import math

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Initial, Fmi2Status

from .slave_support import CallSequence, escape, open_state, seal_state

#: pythonfmu's variable class of each FMI type.
TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}
#: What a refused get answers, per FMI type: never a plausible value.
MISSING = {"Real": math.nan, "Integer": 0, "Boolean": False, "String": ""}
_CASTS = {"Real": float, "Integer": int, "Boolean": bool, "String": str}


class GuardedSlave(Fmi2Slave):
    """A pythonfmu slave whose FMI calls never raise: the accessors, the call sequence and the state plumbing.

    A subclass keeps its parameter values in ``self._values`` and its inputs in
    ``self._inputs`` (by name), registers its variables, the records of its
    table (:class:`double_worm_drive.variables.Variable`), with
    :meth:`_register_all` at the end of its ``__init__``, and defines
    ``_result_getter(var)`` (the getter of an output or calculated parameter)
    and ``_forget()`` (drop what was built from the parameters).  The
    serialized state is sealed under the class name (``seal_state``).
    """

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._calls: CallSequence | None = None  # None while the variables register (pythonfmu reads their starts)
        self._fault: str | None = None  # an illegal call since the last step, refused at the next doStep
        self._values: dict = {}
        self._inputs: dict = {}
        self._initialized = False
        self._error: str | None = None  # why the parameters do not make a model

    def _register_all(self, variables) -> None:
        """Register ``variables`` (records, in value-reference order); then the FMI call sequence starts."""
        for var in variables:
            if var.causality == "parameter":
                getter, setter = self._param_getter(var.name), self._param_setter(var.name)
            elif var.causality == "input":
                getter, setter = self._input_getter(var.name), self._input_setter(var.name)
            else:
                getter, setter = self._result_getter(var), None
            self.register_variable(TYPES[var.kind](
                var.name, causality=Fmi2Causality[var.causality], variability=Fmi2Variability[var.variability],
                initial=Fmi2Initial[var.initial] if var.initial else None, description=var.fmi_description(),
                getter=getter, setter=setter))
        self._calls = CallSequence()

    def _result_getter(self, var):
        """The getter of output or calculated parameter ``var`` (a record)."""
        raise NotImplementedError(f"{type(self).__name__} has no getter for {var.name}")

    def _forget(self) -> None:
        """Drop what was built from the parameters (a parameter changed); the subclass's model."""

    def to_xml(self, model_options=None):
        # the build reads every start value through get_*: no FMI call sequence applies to it
        calls, self._calls = self._calls, None
        try:
            return super().to_xml(model_options if model_options is not None else {})
        finally:
            self._calls = calls

    def log(self, msg, status=Fmi2Status.ok, category=None, debug=None):
        """pythonfmu's log with '%' escaped: the host's logger reads the message as a printf format."""
        super().log(escape(msg), status, category)

    def _illegal(self, message: str) -> None:
        """An error log, and the next doStep is refused repeating ``message``."""
        self.log(message, Fmi2Status.error)
        self._fault = self._fault or message

    def _in_sequence(self, call: str, latch: bool = True) -> bool:
        """False, after an error log, if ``call`` is illegal in the FMI state now.

        ``latch``: the next doStep is refused too.  Not for a get or a set: some hosts (the ecos CLI) read
        every variable right after instantiation and go on; the error log and the missing values
        (NaN, 0, false, "") for such a get say enough.
        """
        refusal = None if self._calls is None else self._calls.refusal(call)
        if refusal is not None:
            if latch:
                self._illegal(refusal)
            else:
                self.log(refusal, Fmi2Status.error)
        return refusal is None

    # --- guarded accessors (pythonfmu's raise, which is fmi2Fatal) ------------
    def _get(self, vrs, kind: str) -> list:
        missing = MISSING[kind]
        if not self._in_sequence(f"fmi2Get{kind}", latch=False):
            return [missing] * len(vrs)
        values = []
        for vr in vrs:
            var = self.vars.get(vr)
            if var is None or not isinstance(var, TYPES[kind]):
                what = "no variable" if var is None else f"{var.name}, a {type(var).__name__}"
                self._illegal(f"fmi2Get{kind}: value reference {vr} is {what}, not a {kind} variable")
                values.append(missing)
                continue
            try:
                values.append(_CASTS[kind](var.getter()))
            except Exception as exc:  # noqa: BLE001 - nothing may cross the FMI boundary
                self._illegal(f"fmi2Get{kind}: {var.name} (value reference {vr}) cannot be read: {exc!r}")
                values.append(missing)
        return values

    def _set(self, vrs, values, kind: str) -> None:
        if not self._in_sequence(f"fmi2Set{kind}", latch=False):
            return
        for vr, value in zip(vrs, values):
            var = self.vars.get(vr)
            if var is None or not isinstance(var, TYPES[kind]) or var.setter is None:
                what = ("no variable" if var is None else f"{var.name}, a {type(var).__name__}"
                        if not isinstance(var, TYPES[kind]) else f"{var.name}, which cannot be set")
                self._illegal(f"fmi2Set{kind}: value reference {vr} is {what}; {value!r} ignored")
            else:
                var.setter(value)

    def get_real(self, vrs):
        return self._get(vrs, "Real")

    def get_integer(self, vrs):
        return self._get(vrs, "Integer")

    def get_boolean(self, vrs):
        return self._get(vrs, "Boolean")

    def get_string(self, vrs):
        return self._get(vrs, "String")

    def set_real(self, vrs, values):
        self._set(vrs, values, "Real")

    def set_integer(self, vrs, values):
        self._set(vrs, values, "Integer")

    def set_boolean(self, vrs, values):
        self._set(vrs, values, "Boolean")

    def set_string(self, vrs, values):
        self._set(vrs, values, "String")

    # --- variable accessors ---------------------------------------------------
    def _param_getter(self, name):
        return lambda: self._values[name]

    def _param_setter(self, name):
        def setter(value):
            if self._initialized:
                self.log(f"parameter {name} cannot be changed after initialization; {value!r} ignored",
                         Fmi2Status.error)
                return
            self._values[name] = value
            self._error = None
            self._forget()
        return setter

    def _input_getter(self, name):
        return lambda: self._inputs[name]

    def _input_setter(self, name):
        def setter(value):
            self._inputs[name] = value
        return setter

    # --- FMI lifecycle shared by both slaves ----------------------------------
    def enter_initialization_mode(self):
        if self._in_sequence("fmi2EnterInitializationMode"):
            self._calls.done("fmi2EnterInitializationMode")

    def terminate(self):
        if self._in_sequence("fmi2Terminate"):
            self._calls.done("fmi2Terminate")

    # --- FMU state --------------------------------------------------------------
    def _refuse_state(self, reason: str) -> None:
        """fmi2SetFMUstate of a state that is not this FMU's: an error log; the instance keeps its state."""
        self._illegal(f"fmi2SetFMUstate / fmi2DeSerializeFMUstate: the state is not one of this FMU's "
                      f"({reason}); the instance keeps its state")

    @classmethod
    def _fmu_state_to_bytes(cls, state) -> bytes:
        return seal_state(cls.__name__, state)

    @classmethod
    def _fmu_state_from_bytes(cls, state: bytes):
        # pythonfmu calls this on the class; a corrupt blob must not raise (fmi2Fatal): it is refused when set
        try:
            return open_state(cls.__name__, state)
        except Exception as exc:  # noqa: BLE001
            return {"corrupt": f"corrupt serialized state: {exc}"}
