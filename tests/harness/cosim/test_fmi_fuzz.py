"""Issue 21, section 4: a call-sequence fuzz test of the FMI 2.0 API of the native FMUs, and its sanitizer replay.

Random sequences of legal and illegal calls (the order of the FMI 2.0 co-simulation state machine,
section 4.2.4, and its violations; unknown value references; wrong types; NaN and infinite values;
zero, negative, denormal and huge steps; wrong communication points; corrupted and forged
serialized states; wrong GUID, empty name and Model-Exchange instantiations) against the plant and
the controller.  The rules, from the standard and the FMUs' contract (docs/using-the-fmu.md):

* no crash: each batch runs in a subprocess, so that a crash is counted, not fatal to pytest;
* no fmi2Fatal;
* no fmi2OK for an illegal call (the oracle below is this file's own model of the state machine,
  independent of the plumbing under test);
* no NaN or infinity in an output after a doStep that returned fmi2OK.

The seed and the size are fixed so CI takes well under a minute (``DWD_FUZZ_SEQUENCES`` raises the
size).  The same sequences replay against a build with ``-fsanitize=address,undefined`` plus
``float-cast-overflow`` (which GCC's ``undefined`` group leaves out: the put_value finding of issue 21),
which must report nothing.

    python test_fmi_fuzz.py FMU SEED SEQUENCES        (one batch; prints one JSON line)
"""
from __future__ import annotations

import ctypes
import json
import math
import os
import random
import shutil
import struct
import subprocess
import sys
import tempfile
import zipfile
import zlib
from pathlib import Path

import pytest

HERE = Path(__file__).resolve()
SEED = 20261218
SEQUENCES = int(os.environ.get("DWD_FUZZ_SEQUENCES", "600"))
BATCHES = 4
CALLS_PER_SEQUENCE = 40
SANITIZERS = ("-fsanitize=address,undefined", "-fsanitize=float-cast-overflow", "-fno-omit-frame-pointer", "-g")

OK, WARNING, DISCARD, ERROR, FATAL = 0, 1, 2, 3, 4
INSTANTIATED, INITIALIZATION, STEP_COMPLETE, STEP_FAILED, TERMINATED = "inst", "init", "step", "failed", "term"
NAN, INF = float("nan"), float("inf")
REALS = [0.0, 0.0, 1.0, -1.0, 0.5, 3.0, 0.01, -2.0, 1e-3, 2e-4, 46.0, 1e10, -1e10, 1e308, -1e308, 5e-324, 3e9, NAN, INF, -INF]
STEPS = [1e-3, 1e-3, 1e-3, 1e-4, 2.5e-3, 0.05, 0.0, -1e-3, NAN, INF, 1e10, 1e300, 5e-324]


# --- the host: a ctypes FMI 2.0 importer ---------------------------------------------------------------

LOGGER = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p)
ALLOC = ctypes.CFUNCTYPE(ctypes.c_void_p, ctypes.c_size_t, ctypes.c_size_t)
FREE = ctypes.CFUNCTYPE(None, ctypes.c_void_p)


class Callbacks(ctypes.Structure):
    _fields_ = [("logger", LOGGER), ("allocateMemory", ALLOC), ("freeMemory", FREE),
                ("stepFinished", ctypes.c_void_p), ("componentEnvironment", ctypes.c_void_p)]


class Host:
    """The FMU's binary loaded by ctypes; every call returns its raw status."""

    def __init__(self, fmu: Path):
        from fmpy import read_model_description

        self.dir = Path(tempfile.mkdtemp(prefix="fuzz-"))
        with zipfile.ZipFile(fmu) as z:
            z.extractall(self.dir)
        md = read_model_description(str(fmu))
        self.guid = md.guid.encode()
        self.identifier = md.coSimulation.modelIdentifier
        self.vars = [(v.valueReference, v.type, v.causality, v.variability, v.name) for v in md.modelVariables]
        self.outputs = [vr for vr, t, c, _v, _n in self.vars if c == "output" and t == "Real"]
        #: the controller's only step size (controller.sampleTime), so that its steps are drawn too
        self.sample_time = next((float(v.start) for v in md.modelVariables if v.name == "controller.sampleTime"), None)
        lib = self.dir / "binaries" / "linux64" / f"{self.identifier}.so"
        self.dll = ctypes.CDLL(str(lib))
        self.messages: list[tuple[int, str]] = []
        libc = ctypes.CDLL(None)
        calloc, free = libc.calloc, libc.free
        calloc.argtypes, calloc.restype = [ctypes.c_size_t, ctypes.c_size_t], ctypes.c_void_p
        free.argtypes, free.restype = [ctypes.c_void_p], None
        self._keep = [LOGGER(self._log), ALLOC(lambda n, s: calloc(n, s)), FREE(lambda p: free(p))]
        self.callbacks = Callbacks(self._keep[0], self._keep[1], self._keep[2], None, None)
        d = self.dll
        d.fmi2Instantiate.restype = ctypes.c_void_p
        d.fmi2Instantiate.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p,
                                      ctypes.POINTER(Callbacks), ctypes.c_int, ctypes.c_int]
        d.fmi2FreeInstance.argtypes = [ctypes.c_void_p]
        d.fmi2FreeInstance.restype = None
        for name in ("fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset"):
            getattr(d, name).argtypes = [ctypes.c_void_p]
        d.fmi2SetupExperiment.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_double, ctypes.c_double,
                                          ctypes.c_int, ctypes.c_double]
        d.fmi2DoStep.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
        self.ctype = {"Real": ctypes.c_double, "Integer": ctypes.c_int, "Boolean": ctypes.c_int,
                      "String": ctypes.c_char_p}
        for kind, ct in self.ctype.items():
            for op in ("Get", "Set"):
                getattr(d, f"fmi2{op}{kind}").argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint),
                                                          ctypes.c_size_t, ctypes.POINTER(ct)]
        d.fmi2GetFMUstate.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_void_p)]
        d.fmi2SetFMUstate.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
        d.fmi2FreeFMUstate.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_void_p)]
        d.fmi2SerializedFMUstateSize.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.POINTER(ctypes.c_size_t)]
        d.fmi2SerializeFMUstate.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_size_t]
        d.fmi2DeSerializeFMUstate.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_size_t,
                                              ctypes.POINTER(ctypes.c_void_p)]

    def _log(self, _env, _instance, status, _category, message):
        self.messages.append((status, (message or b"").decode("utf-8", "replace")))

    def close(self):
        shutil.rmtree(self.dir, ignore_errors=True)

    def values(self, kind: str, values):
        array = (self.ctype[kind] * len(values))()
        for i, v in enumerate(values):
            array[i] = v
        return array


def reseal(blob: bytes) -> bytes:
    """A forged blob: the CRC-32 of fmi2_slave.h's layout (offset 152) recomputed, as a forger would."""
    blob = bytearray(blob)
    blob[152:156] = b"\0\0\0\0"
    struct.pack_into("<I", blob, 152, zlib.crc32(bytes(blob)) & 0xFFFFFFFF)
    return bytes(blob)


# --- one batch: random sequences with this file's own oracle ----------------------------------------------

def run_batch(fmu: Path, seed: int, sequences: int) -> dict:
    host = Host(fmu)
    d, rng = host.dll, random.Random(seed)
    counts = {"calls": 0, "illegal": 0, "ok_steps": 0, "instantiations": 0, "forged": 0}
    violations: list[str] = []
    non_finite: list[str] = []  # the fourth rule, kept apart: see test_no_non_finite_output_after_an_ok_step
    by_vr = {vr: (t, c, v, n) for vr, t, c, v, n in host.vars}
    steps = STEPS + [host.sample_time] * 6 if host.sample_time else STEPS
    known = list(by_vr)
    inputs = [vr for vr, (_t, causality, _v, _n) in by_vr.items() if causality == "input"]

    def check(what: str, status: int, illegal: bool) -> int:
        counts["calls"] += 1
        counts["illegal"] += illegal
        if status == FATAL:
            violations.append(f"{what}: fmi2Fatal")
        if illegal and status == OK:
            violations.append(f"{what}: illegal but fmi2OK")
        return status

    for n in range(sequences):
        kind = rng.random()
        name, fmu_type, guid = b"fuzz", 1, host.guid
        if kind < 0.04:
            name = b""
        elif kind < 0.08:
            fmu_type = 0  # Model Exchange
        elif kind < 0.12:
            guid = b"{00000000-0000-4000-8000-000000000000}"
        bad_instance = (name, fmu_type, guid) != (b"fuzz", 1, host.guid)
        c = d.fmi2Instantiate(name, fmu_type, guid, (host.dir / "resources").as_uri().encode(),
                              ctypes.byref(host.callbacks), 0, rng.random() < 0.5)
        counts["instantiations"] += 1
        counts["calls"] += 1
        counts["illegal"] += bad_instance
        if bad_instance:
            if c:
                violations.append(f"sequence {n}: instantiation {name!r} type {fmu_type} GUID {guid!r} accepted")
                d.fmi2FreeInstance(c)
            continue
        if not c:
            violations.append(f"sequence {n}: a legal instantiation returned NULL: {host.messages[-3:]}")
            continue
        state, time, stop = INSTANTIATED, 0.0, None
        states, blobs = [], []
        if rng.random() < 0.7:  # a legal start, so that most sequences get to step
            check(f"sequence {n} setupExperiment", d.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), False)
            check(f"sequence {n} enterInitializationMode", d.fmi2EnterInitializationMode(c), False)
            if check(f"sequence {n} exitInitializationMode", d.fmi2ExitInitializationMode(c), False) == OK:
                state = STEP_COMPLETE
        for i in range(CALLS_PER_SEQUENCE):
            where = f"sequence {n} call {i}"
            op = rng.choice(["setup", "enter", "exit", "step", "step", "step", "step", "step", "terminate", "reset",
                             "get", "get", "set", "set", "set", "getstate", "setstate", "serialize",
                             "deserialize"])
            if op == "setup":
                stop_defined = rng.random() < 0.3
                stop_value = rng.choice([0.01, 0.1, 1.0, -1.0, NAN])
                start = rng.choice([0.0, 0.0, 0.5, NAN])
                s = check(f"{where} setupExperiment", d.fmi2SetupExperiment(c, 0, 0.0, start, stop_defined,
                                                                            stop_value), state != INSTANTIATED)
                if s == OK:
                    time, stop = start, (stop_value if stop_defined else None)
            elif op == "enter":
                if check(f"{where} enterInitializationMode", d.fmi2EnterInitializationMode(c),
                         state != INSTANTIATED) == OK:
                    state = INITIALIZATION
            elif op == "exit":
                if check(f"{where} exitInitializationMode", d.fmi2ExitInitializationMode(c),
                         state != INITIALIZATION) == OK:
                    state = STEP_COMPLETE
            elif op == "step":
                h = rng.choice(steps)
                t = time if rng.random() < 0.9 else rng.choice([time + 1.0, -1.0, NAN])
                illegal = (state != STEP_COMPLETE or not (math.isfinite(h) and h > 0.0) or not math.isfinite(t)
                           or abs(t - time) > 1e-6 * h + 1e-12 or (stop is not None and t + h > stop + 1e-9))
                s = check(f"{where} doStep({t!r}, {h!r})", d.fmi2DoStep(c, t, h, 1), illegal)
                if s == OK:
                    time = t + h
                    counts["ok_steps"] += 1
                    vrs = (ctypes.c_uint * len(host.outputs))(*host.outputs)
                    out = (ctypes.c_double * len(host.outputs))()
                    g = check(f"{where} getReal after an OK step", d.fmi2GetReal(c, vrs, len(vrs), out), False)
                    bad = [by_vr[vr][3] for vr, y in zip(host.outputs, out) if not math.isfinite(y)]
                    if g == OK and bad:
                        non_finite.append(f"{where}: doStep({t!r}, {h!r}) OK but {bad[:3]} not finite")
                elif s == DISCARD:
                    state = STEP_FAILED
            elif op == "terminate":
                if check(f"{where} terminate", d.fmi2Terminate(c), state not in (STEP_COMPLETE, STEP_FAILED)) == OK:
                    state = TERMINATED
            elif op == "reset":
                if check(f"{where} reset", d.fmi2Reset(c), False) == OK:
                    state, time, stop = INSTANTIATED, 0.0, None
            elif op in ("get", "set"):
                kind = rng.choice(["Real", "Real", "Integer", "Boolean", "String"])
                pool = inputs if op == "set" and inputs and rng.random() < 0.6 else known
                vrs = [rng.choice(pool) if rng.random() < 0.9 else rng.choice([99999, 4294967295, len(known)])
                       for _ in range(rng.choice([1, 1, 2, 3]))]
                unknown = any(vr not in by_vr for vr in vrs)
                mistyped = any(vr in by_vr and by_vr[vr][0] != kind for vr in vrs)
                array_vrs = (ctypes.c_uint * len(vrs))(*vrs)
                if op == "get":
                    illegal = unknown or mistyped or state == INSTANTIATED
                    out = (host.ctype[kind] * len(vrs))()
                    check(f"{where} get{kind}{vrs}", getattr(d, f"fmi2Get{kind}")(c, array_vrs, len(vrs), out), illegal)
                else:
                    if kind == "Real":
                        values = [rng.choice(REALS) for _ in vrs]
                        bad_value = any(not math.isfinite(v) for v in values)
                    elif kind in ("Integer", "Boolean"):
                        values = [rng.choice([0, 1, -1, 2, 3, 24, 2**31 - 1, -2**31]) for _ in vrs]
                        bad_value = False
                    else:
                        values = [rng.choice([b"auto", b"python", b"compiled", b"bad%d%s%n", b"x" * 300, b""])
                                  for _ in vrs]
                        bad_value = any(len(v) >= 256 for v in values)
                    not_settable = any(vr in by_vr and by_vr[vr][1] not in ("parameter", "input") for vr in vrs)
                    fixed_after = any(vr in by_vr and by_vr[vr][1] == "parameter" and by_vr[vr][2] != "tunable"
                                      and state == STEP_COMPLETE for vr in vrs)
                    illegal = (unknown or mistyped or bad_value or not_settable or fixed_after
                               or state not in (INSTANTIATED, INITIALIZATION, STEP_COMPLETE))
                    check(f"{where} set{kind}{vrs}={values!r}",
                          getattr(d, f"fmi2Set{kind}")(c, array_vrs, len(vrs), host.values(kind, values)), illegal)
            elif op == "getstate":
                handle = ctypes.c_void_p()
                if check(f"{where} getFMUstate", d.fmi2GetFMUstate(c, ctypes.byref(handle)), False) == OK:
                    states.append(handle)
            elif op == "setstate" and states:
                handle = rng.choice(states)
                if check(f"{where} setFMUstate", d.fmi2SetFMUstate(c, handle), False) == OK:
                    state, time, stop = None, None, None  # restored: the oracle no longer knows; re-learn
                    break
            elif op == "serialize" and states:
                handle, size = rng.choice(states), ctypes.c_size_t()
                if check(f"{where} serializedSize", d.fmi2SerializedFMUstateSize(c, handle, ctypes.byref(size)),
                         False) == OK:
                    buffer = ctypes.create_string_buffer(size.value)
                    if check(f"{where} serialize", d.fmi2SerializeFMUstate(c, handle, buffer, size.value), False) == OK:
                        blobs.append(buffer.raw)
            elif op == "deserialize":
                if blobs and rng.random() < 0.8:
                    blob = bytearray(rng.choice(blobs))
                    mode = rng.choice(["flip", "forge-nan", "forge-byte", "truncate", "intact"])
                    at = rng.randrange(len(blob))
                    if mode == "flip":
                        blob[at] ^= 1 << rng.randrange(8)
                    elif mode == "forge-nan":
                        at = 156 + 8 * rng.randrange((len(blob) - 156) // 8)
                        blob[at:at + 8] = struct.pack("<d", rng.choice([NAN, INF, 1e300, -0.0, 3e9]))
                    elif mode == "forge-byte":
                        blob[at] = rng.randrange(256)
                    elif mode == "truncate":
                        blob = blob[:at]
                    if mode.startswith("forge"):
                        blob = bytearray(reseal(bytes(blob)))
                        counts["forged"] += 1
                    illegal = mode in ("flip", "truncate") and bytes(blob) not in blobs
                else:
                    blob, illegal = bytearray(rng.randbytes(rng.choice([0, 10, 200]))), True
                handle = ctypes.c_void_p()
                s = check(f"{where} deserialize", d.fmi2DeSerializeFMUstate(c, bytes(blob), len(blob),
                                                                             ctypes.byref(handle)), illegal)
                if s == OK:
                    states.append(handle)
                    if rng.random() < 0.7 and check(f"{where} setFMUstate(deserialized)",
                                                     d.fmi2SetFMUstate(c, handle), False) == OK:
                        # whatever the blob held: a step that returns OK must give finite outputs
                        for k in range(3):
                            s = check(f"{where} doStep after a deserialized state",
                                      d.fmi2DoStep(c, ctypes.c_double(_time(d, c)), 1e-3, 1), False)
                            if s != OK:
                                break
                            vrs = (ctypes.c_uint * len(host.outputs))(*host.outputs)
                            out = (ctypes.c_double * len(host.outputs))()
                            if d.fmi2GetReal(c, vrs, len(vrs), out) == OK:
                                bad = [by_vr[vr][3] for vr, y in zip(host.outputs, out) if not math.isfinite(y)]
                                if bad:
                                    non_finite.append(f"{where}: a deserialized state ({mode}) stepped OK to "
                                                      f"non-finite {bad[:3]}")
                        break  # the oracle does not know the restored phase: next sequence
        for handle in states:
            d.fmi2FreeFMUstate(c, ctypes.byref(handle))
        d.fmi2FreeInstance(c)
    host.close()
    counts["violations"] = violations[:25]
    counts["n_violations"] = len(violations)
    counts["non_finite"] = non_finite[:25]
    return counts


def _time(d, c) -> float:
    """fmi2GetRealStatus(fmi2LastSuccessfulTime): the FMU's own time after a restored state."""
    value = ctypes.c_double(0.0)
    d.fmi2GetRealStatus.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.POINTER(ctypes.c_double)]
    d.fmi2GetRealStatus(c, 2, ctypes.byref(value))
    return value.value


# --- pytest -------------------------------------------------------------------------------------------------

def _batch(fmu: Path, seed: int, sequences: int, env=None) -> tuple[dict, subprocess.CompletedProcess]:
    done = subprocess.run([sys.executable, str(HERE), str(fmu), str(seed), str(sequences)], capture_output=True,
                          text=True, timeout=600, env=env)
    lines = [line for line in done.stdout.splitlines() if line.startswith("{")]
    result = json.loads(lines[-1]) if done.returncode == 0 and lines else None
    return result, done


@pytest.fixture(scope="module")
def native_fmus(tmp_path_factory):
    from harness.cosim.native_build import build_native_controller
    from harness.cosim.native_plant import build_native_plant

    out = tmp_path_factory.mktemp("fuzz-native")
    return {"plant": build_native_plant(out / "plant"), "controller": build_native_controller(out / "controller")}


@pytest.fixture(scope="module")
def fuzz_runs(native_fmus):
    """Every batch of both FMUs, each in its own subprocess: (results, crashes) per FMU."""
    runs = {}
    for which, fmu in native_fmus.items():
        results, crashes = [], []
        for b in range(BATCHES):
            result, done = _batch(fmu, SEED + b, SEQUENCES // BATCHES)
            if result is None:
                crashes.append(f"batch {b}: exit {done.returncode}: {done.stderr[-1500:]}")
            else:
                results.append(result)
        runs[which] = results, crashes
    return runs


@pytest.mark.parametrize("which", ["plant", "controller"])
def test_fmi_call_sequence_fuzz(fuzz_runs, which):
    """No crash, no fmi2Fatal, no fmi2OK for an illegal call."""
    results, crashes = fuzz_runs[which]
    assert not crashes, crashes
    totals = {"calls": 0, "illegal": 0, "ok_steps": 0, "forged": 0}
    for result in results:
        assert result["n_violations"] == 0, result["violations"]
        for key in totals:
            totals[key] += result[key]
    # the draw exercised what it claims (counts of this fixed seed's draw, not of the FMU's answers)
    assert totals["calls"] > 20 * SEQUENCES and totals["illegal"] > 4 * SEQUENCES, totals
    assert totals["ok_steps"] > SEQUENCES // 2 and totals["forged"] > 0, totals


@pytest.mark.parametrize("which", ["plant", "controller"])
def test_no_non_finite_output_after_an_ok_step(fuzz_runs, which):
    results, crashes = fuzz_runs[which]
    assert not crashes, crashes
    found = [v for result in results for v in result["non_finite"]]
    assert not found, found


@pytest.fixture(scope="module")
def sanitized_fmus(tmp_path_factory):
    from harness.cosim.native_build import build_native_controller
    from harness.cosim.native_plant import build_native_plant

    cc = os.environ.get("CC", "cc")
    runtime = subprocess.run([cc, "-print-file-name=libasan.so"], capture_output=True, text=True,
                             check=False).stdout.strip()
    if not runtime or not Path(runtime).is_file():
        pytest.skip(f"the C compiler {cc!r} has no AddressSanitizer runtime (libasan.so)")
    out = tmp_path_factory.mktemp("fuzz-asan")
    try:
        fmus = {"plant": build_native_plant(out / "plant", SANITIZERS),
                "controller": build_native_controller(out / "controller", SANITIZERS)}
    except RuntimeError as exc:
        pytest.skip(f"no sanitizer build with {cc!r}: {str(exc).splitlines()[0]}")
    return fmus, runtime


@pytest.mark.parametrize("which", ["plant", "controller"])
def test_fuzz_sequences_replay_clean_under_asan_and_ubsan(sanitized_fmus, which):
    fmus, runtime = sanitized_fmus
    env = dict(os.environ, LD_PRELOAD=runtime, ASAN_OPTIONS="detect_leaks=0:abort_on_error=1",
               UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1")
    result, done = _batch(fmus[which], SEED, 100, env=env)
    for finding in ("AddressSanitizer", "runtime error", "UndefinedBehaviorSanitizer"):
        assert finding not in done.stderr, done.stderr[-4000:]
    assert result is not None, (done.returncode, done.stderr[-3000:])
    assert result["n_violations"] == 0, result["violations"]
    if which == "plant":
        assert not result["non_finite"], result["non_finite"]


def test_calculated_values_beyond_the_int_range_are_defined_behaviour(sanitized_fmus, tmp_path):
    """put_value converted every double to fmi2Integer first: a mean mesh stiffness of 1e10 N/m is UB."""
    fmus, runtime = sanitized_fmus
    script = tmp_path / "cast.py"
    script.write_text(
        "import sys\n"
        "from harness.cosim.master import Master\n"
        "with Master(sys.argv[1]) as m:\n"
        "    m.run(0.002, 1e-3, parameters={'preset': 'custom', 'custom.meanStiffness': 1e10})\n"
        "    print('MESH', m.get(['mesh.meanStiffness'])['mesh.meanStiffness'])\n")
    env = dict(os.environ, LD_PRELOAD=runtime, ASAN_OPTIONS="detect_leaks=0", UBSAN_OPTIONS="halt_on_error=1")
    done = subprocess.run([sys.executable, str(script), str(fmus["plant"])], capture_output=True, text=True,
                          timeout=300, env=env)
    assert "runtime error" not in done.stderr, done.stderr[-3000:]
    assert done.returncode == 0 and "MESH 10000000000.0" in done.stdout, (done.stdout[-2000:], done.stderr[-2000:])


if __name__ == "__main__":
    print(json.dumps(run_batch(Path(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]))), flush=True)
    sys.stdout.flush()
    os._exit(0)
