"""Motor duty and standstill hunting of a closed-loop record (pure functions on arrays; N.m, rad, s)."""
from __future__ import annotations

import numpy as np


def motor_duty(time, torques: dict, peak_rating: float, rms_rating: float) -> dict:
    """Peak and RMS torque [N.m] of each motor over the record, against the motor's ratings.

    ``torques`` maps a motor's name to its torque samples, each held over the step to the next sample
    (the RMS weights every sample by its step; the last sample, with no step after it, is left out).
    Returns ``{motor: {"peak_Nm", "rms_Nm", "peak_ratio", "rms_ratio"}}``: the ratios are the
    figures over ``peak_rating`` and ``rms_rating`` [N.m] (above 1: the motor is overloaded).
    """
    t = np.asarray(time, dtype=float)
    dt = np.diff(t)
    out = {}
    for name, values in torques.items():
        v = np.asarray(values, dtype=float)
        peak = float(np.max(np.abs(v))) if len(v) else 0.0
        rms = float(np.sqrt(np.sum(v[:-1] ** 2 * dt) / np.sum(dt))) if len(v) > 1 else 0.0
        out[name] = {"peak_Nm": peak, "rms_Nm": rms, "peak_ratio": peak / peak_rating, "rms_ratio": rms / rms_rating}
    return out


def standstill_hunting(time, angle, read_times, window: float) -> dict:
    """Peak-to-peak ``angle`` over the dwell ``window`` [s] that ends at each of ``read_times`` [s].

    Returns ``{"per_dwell": [...], "max": ...}`` in the unit of ``angle``: the table's hunting at rest
    after settling, which a positioning read (the mean over a short window) hides.
    """
    t = np.asarray(time, dtype=float)
    a = np.asarray(angle, dtype=float)
    per = []
    for tr in read_times:
        sel = (t > tr - window - 1e-9) & (t <= tr + 1e-9)
        per.append(float(np.ptp(a[sel])) if np.any(sel) else float("nan"))
    return {"per_dwell": per, "max": float(np.nanmax(per)) if per else float("nan")}
