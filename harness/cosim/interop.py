"""The same input scenario run in three co-simulation masters: fmpy, libcosim and the ecos CLI.

A :class:`Scenario` is a piecewise-constant input schedule, ``events =
[(t, {name: value}), ...]``, with a communication step and a stop time, all
in seconds.  An input set at t applies from the step that starts at t.

* :func:`run_fmpy` — fmpy's ``FMU2Slave`` through :class:`harness.cosim.master.Master`;
* :func:`run_libcosim` — Open Simulation Platform's libcosim (``libcosimpy``),
  in-process, inputs through an override manipulator;
* :func:`run_ecos` — the ``ecos`` command-line master of the ``ecospy`` wheel:
  a native process, so a pythonfmu FMU needs ``LD_PRELOAD`` of this
  interpreter's libpython (:func:`libpython`); the scenario goes in as an
  ecos scenario XML and the result comes back from its CSV (6 decimals).

Each returns ``{name: array}`` of the requested outputs at t_1 ... t_n (the
points after each step).  docs/using-the-fmu.md explains the native-host
requirements.
"""
from __future__ import annotations

import csv
import os
import shutil
import subprocess
import sysconfig
import tempfile
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np


@dataclass(frozen=True)
class Scenario:
    """Piecewise-constant inputs ``events`` [(t [s], {input: value})], step [s] and stop time [s]."""

    events: tuple
    step: float
    stop: float

    @property
    def n_steps(self) -> int:
        n = int(round(self.stop / self.step))
        if n < 1 or abs(n * self.step - self.stop) > 1e-9 * max(1.0, self.stop):
            raise ValueError(f"stop time {self.stop!r} is not a whole number of steps {self.step!r}")
        return n

    def inputs_at(self, k: int) -> dict:
        """Inputs applied over step k, [k h, (k + 1) h)."""
        values: dict = {}
        for t, vals in self.events:
            if int(round(t / self.step)) <= k:
                values.update(vals)
        return values


def run_fmpy(fmu: str | Path, scenario: Scenario, outputs) -> dict:
    """fmpy (``FMU2Slave``): outputs at t_1 ... t_n."""
    from harness.cosim.master import Master

    n, h = scenario.n_steps, scenario.step
    with Master(fmu) as master:
        data = master.run(n * h, h, lambda t, y: scenario.inputs_at(int(round(t / h))), outputs=list(outputs))
    return {name: np.asarray(data[name][1:]) for name in outputs}


def run_libcosim(fmu: str | Path, scenario: Scenario, outputs, instance: str = "plant") -> dict:
    """libcosim (``libcosimpy``): integer-nanosecond time, inputs by an override manipulator."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    n = scenario.n_steps
    step_ns = int(round(scenario.step * 1e9))
    execution = CosimExecution.from_step_size(step_size=step_ns)
    index = execution.add_local_slave(CosimLocalSlave(fmu_path=str(Path(fmu).resolve()), instance_name=instance))
    refs = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
    manipulator = CosimManipulator.create_override()
    execution.add_manipulator(manipulator=manipulator)
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer=observer)
    out_refs = [refs[name] for name in outputs]
    rows = np.empty((n, len(out_refs)))
    for k in range(n):
        vals = scenario.inputs_at(k)
        if vals:
            manipulator.slave_real_values(index, [refs[name] for name in vals], list(vals.values()))
        if not execution.step():
            raise RuntimeError(f"libcosim step {k} (t = {k * scenario.step!r} s) failed")
        rows[k] = observer.last_real_values(index, out_refs)
    return {name: rows[:, i] for i, name in enumerate(outputs)}


def libpython() -> str:
    """Path of this interpreter's shared libpython, which native hosts must preload for pythonfmu FMUs."""
    path = Path(sysconfig.get_config_var("LIBDIR") or "") / (sysconfig.get_config_var("LDLIBRARY") or "")
    if not path.is_file():
        raise FileNotFoundError(f"no shared libpython at {path}: this Python was built without --enable-shared")
    return str(path)


def ecos_binary() -> str:
    """The ``ecos`` CLI inside the ecospy wheel (made executable: pip does not keep the mode bit).

    Found without importing ecospy, whose import loads its library (and libtbb) into this process.
    """
    import importlib.util

    spec = importlib.util.find_spec("ecospy")
    if spec is None or not spec.submodule_search_locations:
        raise FileNotFoundError("the ecospy package is not installed (pip install '.[test]')")
    exe = Path(list(spec.submodule_search_locations)[0]) / "binaries" / "ecos"
    if not os.access(exe, os.X_OK):
        exe.chmod(exe.stat().st_mode | 0o111)
    return str(exe)


def ecos_environment(preload_python: bool = True) -> dict:
    """Environment of an ``ecos`` process: oneTBB from the ``tbb`` wheel on the library path, libpython preloaded.

    The ecos binary links ``libtbb.so.12``.  PyPI's ``tbb`` wheel (test
    extra) installs it into ``<prefix>/lib``; that folder goes first on
    ``LD_LIBRARY_PATH``, so no system package is needed.  ``preload_python``
    adds ``LD_PRELOAD`` of libpython, which pythonfmu FMUs need in a native host.
    """
    env = dict(os.environ)
    lib = Path(sysconfig.get_paths()["data"]) / "lib"
    if (lib / "libtbb.so.12").is_file():
        env["LD_LIBRARY_PATH"] = os.pathsep.join(p for p in (str(lib), env.get("LD_LIBRARY_PATH", "")) if p)
    if preload_python:
        env["LD_PRELOAD"] = libpython()
    return env


def scenario_xml(scenario: Scenario, instance: str) -> str:
    """The scenario as an ecos scenario file (ecos:Scenario / ecos:action t=... / ecos:real value=...)."""
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             '<ecos:Scenario xmlns:ecos="http://github.com/Ecos-platform/ecos">']
    for t, vals in scenario.events:
        lines.append(f'  <ecos:action t={quoteattr(repr(float(t)))}>')
        for name, value in vals.items():
            lines.append(f'    <ecos:variable id={quoteattr(f"{instance}::{name}")}>'
                         f'<ecos:real value={quoteattr(repr(float(value)))}/></ecos:variable>')
        lines.append("  </ecos:action>")
    lines.append("</ecos:Scenario>")
    return "\n".join(lines) + "\n"


def run_ecos(fmu: str | Path, scenario: Scenario, outputs, timeout: float = 600.0) -> dict:
    """The ``ecos simulate`` CLI with ``LD_PRELOAD`` = libpython; outputs at t_1 ... t_n (6 decimals).

    ecos logs each row before it applies the scenario actions of that time,
    so the outputs at row k are those at t_k, as in the other masters.  The
    stop time is padded by half a step because ecos accumulates its time in
    floating point and can stop one step short.
    """
    n, h = scenario.n_steps, scenario.step
    work = Path(tempfile.mkdtemp(prefix="ecos-"))
    try:
        target = work / Path(fmu).name
        shutil.copy(fmu, target)
        instance = "instance"  # the name ecos gives a lone FMU
        (work / "scenario.xml").write_text(scenario_xml(scenario, instance))
        env = ecos_environment()
        cmd = [ecos_binary(), "simulate", "--path", str(target), "--stepSize", repr(h),
               "--stopTime", repr((n + 0.5) * h), "--scenarioConfig", str(work / "scenario.xml"),
               "--noParallel", "--logLevel", "warn"]
        proc = subprocess.run(cmd, cwd=work, env=env, capture_output=True, text=True, timeout=timeout)
        csv_path = work / f"{target.stem}.csv"
        if proc.returncode != 0 or not csv_path.is_file():
            tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
            raise RuntimeError(f"ecos failed (exit {proc.returncode}): {' | '.join(tail)}")
        with csv_path.open() as fh:
            rows = list(csv.reader(fh))
        header = [c.strip() for c in rows[0]]
        col = {name: header.index(f"{instance}::{name}[REAL]") for name in outputs}
        time_col = header.index("time")
        body = [r for r in rows[1:] if r]
        k_of_row = np.rint(np.array([float(r[time_col]) for r in body]) / h).astype(int)
        pick = [int(np.nonzero(k_of_row == k)[0][0]) for k in range(1, n + 1)]
        return {name: np.array([float(body[i][c]) for i in pick]) for name, c in col.items()}
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _unpacked(ssp: str | Path, work: Path) -> Path:
    import zipfile

    target = work / Path(ssp).stem
    with zipfile.ZipFile(ssp) as z:
        z.extractall(target)
    return target


def libcosim_clock(reference, step: float):
    """``reference`` read at the time libcosim hands an FMU at t_k: k h in whole nanoseconds, divided by 1e9.

    libcosim counts time in nanoseconds and converts it to seconds by a division, which differs from
    k h in the last bit at about one step in seven.  A controller's built-in sine reads that time, and a
    one-bit difference in its set point can move a quantised encoder by one count; the harness loop read
    at this clock repeats the libcosim loop bit for bit.
    """
    nanoseconds = int(round(step * 1e9))
    return lambda t: reference(round(t / step) * nanoseconds / 1e9)


def run_ssp_libcosim(ssp: str | Path, step: float, stop: float, outputs) -> dict:
    """The SSP's closed loop in libcosim; ``outputs`` as ``(instance, name)``; values at t_1 ... t_n."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    n = Scenario((), step, stop).n_steps
    work = Path(tempfile.mkdtemp(prefix="ssp-"))
    try:
        execution = CosimExecution.from_ssp_file(ssp_path=str(_unpacked(ssp, work)),
                                                 step_size=int(round(step * 1e9)))
        observer = CosimObserver.create_last_value()
        execution.add_observer(observer=observer)
        index = {}
        for inst, name in outputs:
            i = execution.slave_index_from_instance_name(inst)
            refs = {v.name.decode(): v.reference for v in execution.slave_variables(i)}
            index[(inst, name)] = (i, refs[name])
        rows = np.empty((n, len(outputs)))
        for k in range(n):
            if not execution.step():
                raise RuntimeError(f"libcosim step {k} (t = {k * step!r} s) failed")
            rows[k] = [observer.last_real_values(i, [r])[0] for i, r in index.values()]
        return {key: rows[:, j] for j, key in enumerate(outputs)}
    finally:
        shutil.rmtree(work, ignore_errors=True)


def run_ssp_ecos(ssp: str | Path, step: float, stop: float, outputs, parameter_set: str = "initialValues",
                 timeout: float = 900.0) -> dict:
    """The SSP's closed loop in the ``ecos`` CLI (LD_PRELOAD = libpython); values at t_1 ... t_n."""
    n = Scenario((), step, stop).n_steps
    work = Path(tempfile.mkdtemp(prefix="ecos-ssp-"))
    try:
        target = work / Path(ssp).name
        shutil.copy(ssp, target)
        env = ecos_environment()
        cmd = [ecos_binary(), "simulate", "--path", str(target), "--stepSize", repr(step),
               "--stopTime", repr((n + 0.5) * step), "--parameterSet", parameter_set, "--noParallel",
               "--logLevel", "warn"]
        proc = subprocess.run(cmd, cwd=work, env=env, capture_output=True, text=True, timeout=timeout)
        if proc.returncode != 0:
            tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
            raise RuntimeError(f"ecos failed (exit {proc.returncode}): {' | '.join(tail)}")
        with (work / f"{target.stem}.csv").open() as fh:  # one CSV named after the SSP
            rows = list(csv.reader(fh))
        header = [c.strip() for c in rows[0]]
        tc = header.index("time")
        body = [r for r in rows[1:] if r]
        k_of_row = np.rint(np.array([float(r[tc]) for r in body]) / step).astype(int)
        pick = [int(np.nonzero(k_of_row == k)[0][0]) for k in range(1, n + 1)]
        result = {}
        for inst, name in outputs:
            c = header.index(f"{inst}::{name}[REAL]")
            result[(inst, name)] = np.array([float(body[i][c]) for i in pick])
        return result
    finally:
        shutil.rmtree(work, ignore_errors=True)
