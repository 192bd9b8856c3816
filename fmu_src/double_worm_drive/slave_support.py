"""FMI plumbing shared by the two pythonfmu slaves: the call sequence, log text and the sealed FMU state.

Pure standard library and no pythonfmu import: this module is shipped inside
both FMUs (as ``double_worm_drive_<tag>.slave_support``) and tested on its
own.  The slaves wire it into pythonfmu's ``Fmi2Slave``.

What pythonfmu 0.7 lets a slave answer (its C wrapper, ``fmi2.cpp``): every
call returns fmi2OK unless Python raises, which is fmi2Fatal, and
``do_step`` returning False is fmi2Discard.  The worst status a slave can
return without fmi2Fatal is therefore fmi2OK for every call but
``fmi2DoStep``, and fmi2Discard for that one.  So an illegal call is answered
with an error log naming the call and the state; a refused lifecycle call
changes nothing, and the next ``fmi2DoStep`` is refused with fmi2Discard
repeating the cause (docs/using-the-fmu.md "Known limits of the pythonfmu
FMUs").
"""
from __future__ import annotations

import json
import math
import zlib

__all__ = ["escape", "CallSequence", "seal_state", "open_state", "STATE_MAGIC", "STATE_VERSION"]


def escape(text) -> str:
    """``text`` for a log message: pythonfmu hands it to the host's logger as a printf format, so '%' doubles."""
    return str(text).replace("%", "%%")


#: FMI 2.0 co-simulation states (FMI 2.0 section 4.2.4, the state machine of a co-simulation slave).
INSTANTIATED, INITIALIZATION, STEP_COMPLETE, TERMINATED = "instantiated", "initializationMode", "stepComplete", "terminated"
_ALL = (INSTANTIATED, INITIALIZATION, STEP_COMPLETE, TERMINATED)
#: The states in which each call is allowed, and the state it leads to (None: unchanged).
_CALLS = {
    "fmi2SetupExperiment": ((INSTANTIATED,), None),
    "fmi2EnterInitializationMode": ((INSTANTIATED,), INITIALIZATION),
    "fmi2ExitInitializationMode": ((INITIALIZATION,), STEP_COMPLETE),
    "fmi2DoStep": ((STEP_COMPLETE,), None),
    "fmi2Terminate": ((STEP_COMPLETE,), TERMINATED),
    "fmi2Get": ((INITIALIZATION, STEP_COMPLETE, TERMINATED), None),   # fmi2GetReal ... fmi2GetString
    "fmi2Set": ((INSTANTIATED, INITIALIZATION, STEP_COMPLETE), None),  # fmi2SetReal ... fmi2SetString
    "fmi2GetFMUstate": (_ALL, None),
    "fmi2SetFMUstate": (_ALL, None),
}


class CallSequence:
    """The FMI state of one slave instance: which calls are legal now.

    ``refusal(call)`` is None for a legal call, else the message that names
    the call, the state and where it is allowed; ``done(call)`` moves to the
    call's next state.  A refused step leaves the instance step-complete, as
    the native FMUs do (their fmi2Error for a refused step).
    """

    def __init__(self, state: str = INSTANTIATED):
        self.state = state

    @staticmethod
    def _rule(call: str):
        return _CALLS[call] if call in _CALLS else _CALLS[call[:7]]  # fmi2GetReal -> fmi2Get

    def refusal(self, call: str) -> str | None:
        allowed, _next = self._rule(call)
        if self.state in allowed:
            return None
        return f"{call} is not allowed in state {self.state} (allowed in: {', '.join(allowed)})"

    def done(self, call: str) -> None:
        _allowed, following = self._rule(call)
        if following is not None:
            self.state = following


#: First line of a serialized pythonfmu state of this project, then "<version> <crc32> <length>\n" and the JSON.
STATE_MAGIC = b"double-worm-drive pythonfmu state\n"
STATE_VERSION = 1


def seal_state(model: str, state: dict) -> bytes:
    """The bytes of ``state`` (a JSON object) of slave class ``model``: versioned and CRC-32 checked.

    Non-finite floats are stored as strings ("nan", "inf"), so that the payload
    is strict JSON.
    """
    payload = json.dumps({"model": model, "state": _strict(state)}, sort_keys=True,
                         allow_nan=False).encode("utf-8")
    return STATE_MAGIC + f"{STATE_VERSION} {zlib.crc32(payload):08x} {len(payload)}\n".encode("ascii") + payload


def open_state(model: str, blob: bytes) -> dict:
    """The state that :func:`seal_state` sealed for ``model``; ``ValueError`` naming why a blob is not one."""
    blob = bytes(blob)
    if not blob.startswith(STATE_MAGIC):
        raise ValueError(f"not a serialized state of this FMU ({len(blob)} bytes without its header)")
    header, sep, payload = blob[len(STATE_MAGIC):].partition(b"\n")
    try:
        version, crc, length = header.decode("ascii").split(" ")
        version, crc, length = int(version), int(crc, 16), int(length)
    except ValueError:
        raise ValueError("the serialized state's header is damaged") from None
    if version != STATE_VERSION:
        raise ValueError(f"serialized-state format version {version}, this FMU reads version {STATE_VERSION}")
    if not sep or length != len(payload):
        raise ValueError(f"the serialized state is {len(payload)} bytes long, its header says {length}")
    if zlib.crc32(payload) != crc:
        raise ValueError("checksum mismatch: the serialized state is corrupt")
    try:
        document = json.loads(payload.decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as exc:
        raise ValueError(f"the serialized state is not JSON ({exc})") from None
    if not isinstance(document, dict) or document.get("model") != model or not isinstance(document.get("state"), dict):
        raise ValueError(f"the serialized state belongs to {document.get('model') if isinstance(document, dict) else '?'!r}, "
                         f"not to {model!r}")
    return _floats(document["state"])


_NON_FINITE = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}


def _strict(value):
    if isinstance(value, float) and not math.isfinite(value):
        return {"float": repr(value)}
    if isinstance(value, dict):
        return {k: _strict(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_strict(v) for v in value]
    return value


def _floats(value):
    if isinstance(value, dict):
        if set(value) == {"float"} and value["float"] in _NON_FINITE:
            return _NON_FINITE[value["float"]]
        return {k: _floats(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_floats(v) for v in value]
    return value
