"""Fixed-step FMI 2.0 co-simulation master on fmpy's ``FMU2Slave``.

One instance is instantiated once and ``reset()`` between runs.  Time is
integer: ``t_k = t0 + k h``.  Each run follows the FMI lifecycle inside
``try/finally``; an FMU error becomes :class:`SimulationError`, which names
the step, the time and the FMU's log messages and keeps the data recorded
up to that step.
"""
from __future__ import annotations

import shutil
import time
from pathlib import Path
from typing import Callable, Mapping

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, defaultCallbacks
from fmpy.fmi1 import FMICallException

#: (t, outputs of the previous communication point) -> {input name: value}
InputFunction = Callable[[float, Mapping[str, float]], Mapping[str, float]]

_STATUS = {0: "ok", 1: "warning", 2: "discard", 3: "error", 4: "fatal", 5: "pending"}

#: The plant FMU the CLI and the campaigns use unless told otherwise (relative to the working directory).
DEFAULT_FMU = Path("dist") / "native" / "DoubleWormDrive.fmu"


def require_fmu(path: str | Path) -> Path:
    """``path`` if it is an FMU (a zip archive with modelDescription.xml); else ``FileNotFoundError`` saying why."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"FMU not found: {path}; build the FMUs with `python -m harness build` "
                                f"(or `double-worm-drive build`; `--out DIR` for another folder than dist/)")
    import zipfile

    try:
        with zipfile.ZipFile(path) as archive:
            archive.getinfo("modelDescription.xml")
    except (zipfile.BadZipFile, KeyError, OSError) as exc:
        why = "it has no modelDescription.xml" if isinstance(exc, KeyError) else f"it is not a zip archive ({exc})"
        raise FileNotFoundError(f"{path} is not an FMU: {why}; build the FMUs with `python -m harness build`") from None
    return path


class SimulationError(RuntimeError):
    """An FMI call failed.  ``step``, ``time``, ``messages`` and ``partial`` (recorded data) describe it."""

    def __init__(self, message: str, step: int | None, time: float | None, messages: list[str], partial=None):
        super().__init__(message)
        self.step, self.time, self.messages, self.partial = step, time, messages, partial


class MissingVariableError(KeyError):
    """The FMU has no variable of that name: usually the wrong FMU (the controller passed as the plant)."""

    def __init__(self, name: str, fmu_path: Path, model_identifier: str):
        super().__init__(name)
        self.name, self.fmu_path, self.model_identifier = name, fmu_path, model_identifier

    def __str__(self) -> str:  # KeyError's str() would quote the whole message
        return (f"the FMU {self.fmu_path} ({self.model_identifier}) has no variable {self.name}; "
                f"is it the FMU this command expects?")


class Master:
    """Co-simulation of one FMU with a fixed communication step.

    Parameters
    ----------
    fmu_path : path of the ``.fmu``.
    instance_name : FMI instance name.
    """

    def __init__(self, fmu_path: str | Path, instance_name: str = "plant"):
        self.fmu_path = require_fmu(fmu_path)
        try:
            self.model_description = read_model_description(str(self.fmu_path))
        except Exception as exc:  # noqa: BLE001 - fmpy raises several types for a broken archive
            raise ValueError(f"cannot read FMU {self.fmu_path}: {exc}") from None
        if self.model_description.coSimulation is None:
            raise ValueError(f"{self.fmu_path} is not a co-simulation FMU")
        self.variables = {v.name: v for v in self.model_description.modelVariables}
        self.inputs = [v.name for v in self.model_description.modelVariables if v.causality == "input"]
        self.outputs = [v.name for v in self.model_description.modelVariables if v.causality == "output"]
        self._unzip_dir = extract(str(self.fmu_path))
        self.messages: list[str] = []
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        self._callbacks.allocateMemory = defaultCallbacks.allocateMemory
        self._callbacks.freeMemory = defaultCallbacks.freeMemory
        self._slave = FMU2Slave(guid=self.model_description.guid, unzipDirectory=self._unzip_dir,
                                modelIdentifier=self.model_description.coSimulation.modelIdentifier,
                                instanceName=instance_name)
        self._slave.instantiate(callbacks=self._callbacks, loggingOn=True)
        self._used = False
        self._closed = False
        #: wall time spent inside fmi2DoStep during the last :meth:`run`, and over the instance's life [s]
        self.step_seconds = 0.0
        self.total_step_seconds = 0.0

    @property
    def extracted_dir(self) -> Path:
        """Folder the FMU archive was extracted to (removed by :meth:`close`)."""
        return Path(self._unzip_dir)

    # --- logging ------------------------------------------------------------
    def _log(self, env, instance, status, category, message):
        text = message.decode("utf-8", "replace") if message else ""
        self.messages.append(f"[{_STATUS.get(status, status)}] {text}")

    # --- variable access ------------------------------------------------------
    def _missing(self, name: str) -> MissingVariableError:
        return MissingVariableError(name, self.fmu_path, self.model_description.coSimulation.modelIdentifier)

    def _variable(self, name: str):
        var = self.variables.get(name)
        if var is None:
            raise self._missing(name)
        return var

    def _vr(self, name: str) -> int:
        return self._variable(name).valueReference

    def set(self, values: Mapping[str, object]) -> None:
        """Set variables of any type by name."""
        s = self._slave
        for name, value in values.items():
            var = self._variable(name)
            vr = [var.valueReference]
            if var.type == "Real":
                s.setReal(vr, [float(value)])
            elif var.type in ("Integer", "Enumeration"):
                s.setInteger(vr, [int(value)])
            elif var.type == "Boolean":
                s.setBoolean(vr, [bool(value)])
            else:
                s.setString(vr, [str(value)])

    def get(self, names) -> dict:
        """Read variables of any type by name."""
        out = {}
        for name in names:
            var = self._variable(name)
            vr = [var.valueReference]
            if var.type == "Real":
                out[name] = self._slave.getReal(vr)[0]
            elif var.type in ("Integer", "Enumeration"):
                out[name] = self._slave.getInteger(vr)[0]
            elif var.type == "Boolean":
                out[name] = self._slave.getBoolean(vr)[0]
            else:
                out[name] = self._slave.getString(vr)[0]
        return out

    # --- simulation -----------------------------------------------------------
    def _reader(self, names: list[str]):
        """A function that reads the variables ``names`` with one fmi2GetReal and one fmi2GetInteger call.

        It returns ``{name: value}``.  The value-reference arrays and the value buffers
        are built once; Boolean and String variables are read one call each.
        """
        from fmpy.fmi2 import fmi2Integer, fmi2Real, fmi2ValueReference

        groups = {}
        for name in names:
            var = self._variable(name)
            groups.setdefault("Integer" if var.type == "Enumeration" else var.type, []).append(name)
        s = self._slave
        calls = []
        for kind, ctype, function in (("Real", fmi2Real, "fmi2GetReal"), ("Integer", fmi2Integer, "fmi2GetInteger")):
            group = groups.pop(kind, [])
            if group:
                vrs = (fmi2ValueReference * len(group))(*(self.variables[n].valueReference for n in group))
                calls.append((getattr(s, function), vrs, len(group), (ctype * len(group))(), group))
        rest = [n for group in groups.values() for n in group]

        def read() -> dict:
            values: dict = {}
            for function, vrs, count, buffer, group in calls:
                function(s.component, vrs, count, buffer)
                values.update(zip(group, buffer))
            if rest:
                values.update(self.get(rest))
            return values
        return read

    def _writer(self):
        """A function that sets Real variables with one fmi2SetReal call (other types through :meth:`set`)."""
        from fmpy.fmi2 import fmi2Real, fmi2ValueReference

        s = self._slave
        plans: dict = {}

        def write(values: Mapping[str, object]) -> None:
            key = tuple(values)
            plan = plans.get(key)
            if plan is None:
                reals = [n for n in key if n in self.variables and self.variables[n].type == "Real"]
                others = [n for n in key if n not in reals]
                vrs = (fmi2ValueReference * len(reals))(*(self.variables[n].valueReference for n in reals))
                plan = plans[key] = (reals, vrs, (fmi2Real * len(reals))(), others)
            reals, vrs, buffer, others = plan
            if reals:
                for i, name in enumerate(reals):
                    buffer[i] = values[name]
                s.fmi2SetReal(s.component, vrs, len(reals), buffer)
            if others:
                self.set({n: values[n] for n in others})
        return write

    def run(self, stop_time: float, step: float = 1e-3, inputs: InputFunction | None = None,
            parameters: Mapping[str, object] | None = None, outputs=None, start_time: float = 0.0,
            progress: Callable[[int, int], None] | None = None) -> np.ndarray:
        """Simulate from ``start_time`` to ``stop_time`` with communication step ``step`` [s].

        ``inputs(t, y)`` gives the inputs applied over [t, t + step) from the
        outputs ``y`` at ``t``.  ``progress(k, n)``, if given, is called every
        500 steps.  Returns a structured array with ``time``, the inputs and the
        outputs at every communication point.  Each step costs one
        fmi2GetReal, one fmi2GetInteger and one fmi2SetReal call, with
        value-reference arrays built once and the record preallocated.
        """
        if self._closed:
            raise RuntimeError("master is closed")
        if not (step > 0.0):
            raise ValueError(f"communication step {step!r} must be positive")
        n = int(round((stop_time - start_time) / step))
        if n < 1 or abs(start_time + n * step - stop_time) > 1e-9 * max(1.0, abs(stop_time)):
            raise ValueError(f"stop time {stop_time!r} is not start time plus a whole number of steps {step!r}")
        out_names = list(outputs) if outputs is not None else self.outputs
        in_names = list(self.inputs)
        columns = ["time"] + in_names + out_names
        record = np.zeros((n + 1, len(columns)))
        read_outputs, read_inputs, write_inputs = self._reader(out_names), self._reader(in_names), self._writer()
        s = self._slave
        k = None
        t = start_time
        try:
            self.start(start_time, stop_time, parameters, partial=self._structured(record[:0], columns))
            current = read_inputs() if in_names else {}
            do_step, component, clock = s.fmi2DoStep, s.component, time.perf_counter
            for k in range(n + 1):
                t = start_time + k * step
                y = read_outputs()
                if inputs is not None:
                    u = inputs(t, y)
                    if u:
                        write_inputs(u)
                        current.update(u)
                record[k] = [t] + [current[name] for name in in_names] + [y[name] for name in out_names]
                if k < n:
                    t_step = clock()
                    do_step(component, t, step, 1)
                    dt_step = clock() - t_step
                    self.step_seconds += dt_step
                    self.total_step_seconds += dt_step
                if progress is not None and (k % 500 == 0 or k == n):
                    progress(k, n)
        except FMICallException as exc:
            where = "initialization" if k is None else f"step {k} (t = {t!r} s)"
            log = "; ".join(self.messages) or "no log message"
            raise SimulationError(f"FMU call failed at {where}: {exc}; FMU log: {log}",
                                  k, None if k is None else t, list(self.messages),
                                  partial=self._structured(record[:k] if k else record[:0], columns)) from None
        finally:
            self.finish()
        return self._structured(record, columns)

    def start(self, start_time: float, stop_time: float, parameters: Mapping[str, object] | None = None,
              partial=None) -> None:
        """Begin a run: reset a used instance, set up the experiment and ``parameters``, initialize.

        Raises :class:`SimulationError` (with ``partial`` as its data) when the FMU reports a failed
        initialization by an error log rather than a status.  End the run with :meth:`finish`.
        """
        if self._closed:
            raise RuntimeError("master is closed")
        s = self._slave
        self.messages.clear()
        self.step_seconds = 0.0
        if self._used:
            s.reset()
        self._used = True
        s.setupExperiment(startTime=start_time, stopTime=stop_time)
        if parameters:
            self.set(parameters)
        s.enterInitializationMode()
        s.exitInitializationMode()
        init_errors = [m for m in self.messages if m.startswith(("[error]", "[fatal]"))]
        if init_errors:
            # a slave that reports a failed initialization by an error log, not a status
            raise SimulationError("FMU initialization failed: " + "; ".join(init_errors),
                                  None, None, list(self.messages), partial=partial)

    def finish(self) -> None:
        """End a run begun by :meth:`start` (fmi2Terminate; a failing terminate is ignored)."""
        try:
            self._slave.terminate()
        except FMICallException:
            pass

    def fmi_functions(self) -> dict:
        """The instance's component and the addresses of its fmi2GetReal, fmi2GetInteger, fmi2SetReal and
        fmi2DoStep, for a compiled loop that calls the FMU's binary directly."""
        import ctypes

        s = self._slave
        out = {"component": s.component}
        for name in ("fmi2GetReal", "fmi2GetInteger", "fmi2SetReal", "fmi2DoStep"):
            out[name] = ctypes.cast(getattr(s.dll, name), ctypes.c_void_p).value
        return out

    @staticmethod
    def _structured(record: np.ndarray, columns: list[str]) -> np.ndarray:
        """The 2-D float record as a structured array with one field per column."""
        out = np.empty(len(record), dtype=[(name, float) for name in columns])
        for i, name in enumerate(columns):
            out[name] = record[:, i]
        return out

    # --- lifecycle ------------------------------------------------------------
    def close(self) -> None:
        """Free the instance and remove the extracted FMU."""
        if not self._closed:
            self._closed = True
            try:
                # fmi2FreeInstance without fmpy's freeLibrary(): a pythonfmu binary must stay
                # loaded while Python objects it created (log records, tracebacks) may live on;
                # unloading it makes the garbage collector crash later.
                self._slave.fmi2FreeInstance(self._slave.component)
            finally:
                shutil.rmtree(self._unzip_dir, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
