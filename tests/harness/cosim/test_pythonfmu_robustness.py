"""Issue 21, section 3: the pythonfmu FMUs against the faults an FMI call-sequence fuzzer found.

* '%' in host text reached the host's logger, which reads the message as a printf format: a string
  parameter ``bad%d%s%n`` segfaulted a host that formats (exit 139).  The host here formats every
  message with the C library's ``snprintf`` and no arguments, as such a host does;
* a huge communication step wrapped in a C long (``doStep(0, 1e300)`` returned OK and did nothing,
  ``doStep(1e20)`` never returned): it is refused with fmi2Discard naming integrator.MAX_SUBSTEPS;
* out-of-order calls were answered OK without a word: each logs an error naming the call and the
  FMI state, and the next doStep is refused (fmi2Discard: the worst non-fatal status pythonfmu 0.7
  lets a slave return, see double_worm_drive/slave_support.py);
* a serialized state had no integrity check: a one-digit edit changed the trajectory silently; the
  blob is now versioned and CRC-checked and refused when set;
* an empty instance name: every step refused.

Every case runs in a subprocess that leaves by ``os._exit`` (pythonfmu 0.7's exit-time heap
corruption, docs/using-the-fmu.md), and no call may return fmi2Fatal.  The expected behaviour is the
FMI 2.0 standard's call sequence (section 4.2.4), not a value taken from the slave.
"""
from __future__ import annotations

import subprocess
import sys

import pytest

_HOST = r'''
import ctypes, math, os, sys
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE

fmu, identifier, case = sys.argv[1], sys.argv[2], sys.argv[3]
md = read_model_description(fmu)
vr = {v.name: v.valueReference for v in md.modelVariables}
libc = ctypes.CDLL(None)
LOG = []

def logger(env, instance, status, category, message):
    # a host that formats the message, as the FMI 2.0 logger's signature (printf-style) allows
    buffer = ctypes.create_string_buffer(4096)
    libc.snprintf(buffer, ctypes.c_size_t(4096), message)
    LOG.append((status, buffer.value.decode("utf-8", "replace")))

callbacks = fmi2CallbackFunctions()
callbacks.logger = fmi2CallbackLoggerTYPE(logger)
calloc, free = libc.calloc, libc.free
calloc.argtypes, calloc.restype = [ctypes.c_size_t, ctypes.c_size_t], ctypes.c_void_p
free.argtypes, free.restype = [ctypes.c_void_p], None
callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
STATUSES = []

def call(f, *args):
    """The status of one FMI call (fmpy raises above fmi2Warning); the result, if any."""
    try:
        result = f(*args)
        STATUSES.append(0)
        return 0, result
    except FMICallException as exc:
        STATUSES.append(exc.status)
        return exc.status, None

def say(*words):
    print("VERDICT", *words, flush=True)

def errors():
    found = [m for s, m in LOG if s == 3]
    LOG.clear()
    return found

def new(name="host"):
    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu), modelIdentifier=identifier, instanceName=name)
    s.instantiate(callbacks=callbacks, loggingOn=True)
    return s

def start(s):
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()

if case == "percent":
    s = new("p%s%s%s%n")
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setString([vr["solver.kernel"]], ["bad%d%s%s%n"])
    s.exitInitializationMode()
    status, _ = call(s.doStep, 0.0, 1e-3)
    text = " | ".join(m for _s, m in LOG)
    say("step", status)
    say("literal", "'bad%d%s%s%n'" in text)
elif case == "controller-sequence":
    s = new()
    say("doStep_instantiated", call(s.doStep, 0.0, 1e-4)[0], bool(errors()))
    say("terminate_instantiated", call(s.terminate)[0], bool(errors()))
    start(s)
    errors()
    say("latched_doStep", call(s.doStep, 0.0, s.getReal([vr["controller.sampleTime"]])[0])[0], bool(errors()))
    state = s.getFMUstate()
    blob = bytearray(s.serializeFMUstate(state))
    blob[-3] = ord("9") if blob[-3] != ord("9") else ord("1")
    s.setFMUstate(s.deSerializeFMUstate(bytes(blob)))
    say("edited_state", any("checksum mismatch" in m for m in errors()))
elif case == "huge-steps":
    s = new()
    start(s)
    for h in (1e300, 1e20, 1.7e308):
        status, _ = call(s.doStep, 0.0, h)
        say("step", h, status, any("MAX_SUBSTEPS" in m for m in errors()))
    status, _ = call(s.doStep, 0.0, 1e-3)
    say("after", status, s.getReal([vr["table.angle"]])[0] == s.getReal([vr["table.angle"]])[0])
elif case == "sequence":
    s = new()
    seen = []
    seen.append(("doStep instantiated", call(s.doStep, 0.0, 1e-3)[0], errors()))
    seen.append(("exitInit instantiated", call(s.exitInitializationMode)[0], errors()))
    seen.append(("terminate instantiated", call(s.terminate)[0], errors()))
    seen.append(("getReal instantiated", call(s.getReal, [vr["table.angle"]])[0], errors()))
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    errors()
    seen.append(("second enterInit", call(s.enterInitializationMode)[0], errors()))
    seen.append(("setupExperiment in initialization", call(s.setupExperiment, False, 0.0, 0.0)[0], errors()))
    s.exitInitializationMode()
    errors()
    seen.append(("latched doStep", call(s.doStep, 0.0, 1e-3)[0], errors()))
    seen.append(("good doStep", call(s.doStep, 0.0, 1e-3)[0], errors()))
    s.terminate()
    errors()
    seen.append(("doStep terminated", call(s.doStep, 1e-3, 1e-3)[0], errors()))
    seen.append(("second terminate", call(s.terminate)[0], errors()))
    for what, status, logged in seen:
        say(what.replace(" ", "_"), status, bool(logged), all("not allowed in state" in m or "refused" in m for m in logged))
elif case == "bad-references":
    s = new()
    start(s)
    of_type = {t: next(v.valueReference for v in md.modelVariables if v.type == t and v.causality == "parameter")
               for t in ("Real", "Integer")}
    step = s.getReal([vr["controller.sampleTime"]])[0] if "controller.sampleTime" in vr else 1e-3
    errors()
    for what, f, args in (("getReal_unknown", s.getReal, ([99999],)), ("setReal_unknown", s.setReal, ([99999], [1.0])),
                          ("setReal_on_Integer", s.setReal, ([of_type["Integer"]], [0.5])),
                          ("getInteger_on_Real", s.getInteger, ([of_type["Real"]],)),
                          ("getString_on_Real", s.getString, ([of_type["Real"]],))):
        status, _ = call(f, *args)
        logged = errors()
        refused, _ = call(s.doStep, 0.0, step)
        errors()
        say(what, status, any(f"value reference {args[0][0]}" in m for m in logged), refused)
    say("good_doStep", call(s.doStep, 0.0, step)[0])
elif case == "empty-name":
    s = new("")
    start(s)
    status, _ = call(s.doStep, 0.0, 1e-3)
    say("step", status, any("instance name is empty" in m for m in errors()))
elif case == "state":
    u = vr["motorA.torque"]
    s = new()
    start(s)
    for k in range(5):
        s.setReal([u], [0.5 * math.sin(k)])
        s.doStep(k * 1e-3, 1e-3)
    state = s.getFMUstate()
    blob = bytes(s.serializeFMUstate(state))
    out = vr["table.angle"]

    def run_from():
        rows = []
        for k in range(5, 10):
            s.setReal([u], [0.5 * math.sin(k)])
            s.doStep(k * 1e-3, 1e-3)
            rows.append(s.getReal([out])[0])
        return rows

    reference = run_from()
    s.setFMUstate(s.deSerializeFMUstate(blob))
    say("roundtrip", run_from() == reference)
    digits = [i for i, c in enumerate(blob) if chr(c).isdigit() and i > blob.index(b"{")]
    refused = 0
    edits = digits[:: max(1, len(digits) // 40)][:40]
    for i in edits:
        edited = bytearray(blob)
        edited[i] = ord("7") if edited[i] != ord("7") else ord("3")
        s.setFMUstate(s.deSerializeFMUstate(bytes(edited)))
        logged = errors()
        if any("checksum mismatch" in m for m in logged):
            refused += 1
    say("edits", len(edits), refused)
    for name, bad in (("garbage", b"\x00\xff" * 40), ("json", b'{"values": {}}'), ("empty", b""),
                      ("truncated", blob[: len(blob) // 2])):
        status, handle = call(s.deSerializeFMUstate, bad)
        if handle is not None:
            status = call(s.setFMUstate, handle)[0]
        say("blob", name, status, any("corrupt serialized state" in m for m in errors()))
    s.setFMUstate(s.deSerializeFMUstate(blob))
    say("after", run_from() == reference)
say("fatal", 4 in STATUSES)
sys.stdout.flush()
os._exit(0)
'''


def _run(fmu, identifier: str, case: str, tmp_path) -> dict:
    script = tmp_path / "host.py"
    script.write_text(_HOST)
    done = subprocess.run([sys.executable, str(script), str(fmu), identifier, case], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, (done.returncode, done.stdout[-3000:], done.stderr[-3000:])
    verdicts = {}
    for line in done.stdout.splitlines():
        if line.startswith("VERDICT "):
            words = line.split()[1:]
            verdicts[" ".join(words[:-1]) if words[0] == "step" and len(words) > 3 else words[0]] = words[1:]
            verdicts.setdefault("_lines", []).append(words)
    assert verdicts.get("fatal") == ["False"], done.stdout[-3000:]
    return verdicts


def test_percent_in_host_text_reaches_a_formatting_host_literally(plant_fmu, tmp_path):
    verdicts = _run(plant_fmu, "DoubleWormDrive", "percent", tmp_path)
    assert verdicts["step"] == ["2"] and verdicts["literal"] == ["True"]


def test_the_controller_shares_the_call_sequence_and_the_sealed_state(controller_fmu, tmp_path):
    lines = {w[0]: w[1:] for w in _run(controller_fmu, "PositionController", "controller-sequence", tmp_path)["_lines"]}
    assert lines["doStep_instantiated"] == ["2", "True"]
    assert lines["terminate_instantiated"][1:] == ["True"]
    assert lines["latched_doStep"] == ["2", "True"]
    assert lines["edited_state"] == ["True"]


@pytest.mark.parametrize("which", ["plant", "controller"])
def test_both_slaves_refuse_a_bad_value_reference_or_type_with_a_log_and_a_refused_step(which, plant_fmu,
                                                                                       controller_fmu, tmp_path):
    """pythonfmu 0.7's own accessors raise here (fmi2Fatal, then a double free in the host).  The slaves' one
    base (double_worm_drive/slave_base.py) answers with an error log naming the value reference, and the next
    doStep is refused with fmi2Discard: the error status a pythonfmu slave can give."""
    fmu, identifier = (plant_fmu, "DoubleWormDrive") if which == "plant" else (controller_fmu, "PositionController")
    lines = {w[0]: w[1:] for w in _run(fmu, identifier, "bad-references", tmp_path)["_lines"]}
    for call in ("getReal_unknown", "setReal_unknown", "setReal_on_Integer", "getInteger_on_Real",
                 "getString_on_Real"):
        assert lines[call][1:] == ["True", "2"], (call, lines)   # logged, and the next doStep is fmi2Discard
    assert lines["good_doStep"] == ["0"]


def test_huge_steps_are_refused_by_name_and_the_instance_goes_on(plant_fmu, tmp_path):
    lines = _run(plant_fmu, "DoubleWormDrive", "huge-steps", tmp_path)["_lines"]
    steps = [w for w in lines if w[0] == "step"]
    assert [w[2:] for w in steps] == [["2", "True"]] * 3, steps   # fmi2Discard, the limit named
    assert lines[-2][1:] == ["0", "True"]                         # the next normal step works


def test_out_of_order_calls_are_logged_and_never_answered_with_a_silent_ok(plant_fmu, tmp_path):
    lines = {w[0]: w[1:] for w in _run(plant_fmu, "DoubleWormDrive", "sequence", tmp_path)["_lines"]}
    for call in ("doStep_instantiated", "latched_doStep", "doStep_terminated"):
        assert lines[call] == ["2", "True", "True"], (call, lines)    # fmi2Discard with an error log
    for call in ("exitInit_instantiated", "terminate_instantiated", "getReal_instantiated", "second_enterInit",
                 "setupExperiment_in_initialization", "second_terminate"):
        assert lines[call][1:] == ["True", "True"], (call, lines)    # an error log naming the call and state
    assert lines["good_doStep"] == ["0", "False", "True"]


def test_an_empty_instance_name_refuses_every_step(plant_fmu, tmp_path):
    lines = _run(plant_fmu, "DoubleWormDrive", "empty-name", tmp_path)["_lines"]
    assert lines[0][1:] == ["2", "True"]


def test_serialized_states_are_checksummed_and_a_bad_blob_is_refused_when_set(plant_fmu, tmp_path):
    lines = {(w[0], w[1]) if w[0] == "blob" else w[0]: w[1:] for w in
             _run(plant_fmu, "DoubleWormDrive", "state", tmp_path)["_lines"]}
    assert lines["roundtrip"] == ["True"] and lines["after"] == ["True"]
    edits, refused = map(int, lines["edits"])
    assert edits >= 20 and refused == edits
    for name in ("garbage", "json", "empty", "truncated"):
        assert lines[("blob", name)][-1] == "True", (name, lines)
