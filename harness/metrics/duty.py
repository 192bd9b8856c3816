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
    for sel in window_samples(t, read_times, window):
        sel_a = a[sel]
        per.append(float(np.ptp(sel_a)) if len(sel_a) else float("nan"))
    return {"per_dwell": per, "max": float(np.nanmax(per)) if per else float("nan")}


def window_samples(time, read_times, window: float) -> list:
    """For each of ``read_times`` [s], the samples with ``tr - window < time <= tr`` (1e-9 s slack on
    both ends), as an index (a slice, or a boolean mask when ``time`` does not increase strictly).

    A record's time is its steps k h, increasing: two binary searches per window then select the same
    samples, in the same order, as the mask over the whole record (one pass of 10^6 samples each).
    """
    t = np.asarray(time, dtype=float)
    if len(t) > 1 and bool(np.all(t[1:] > t[:-1])):
        lows = np.searchsorted(t, [tr - window - 1e-9 for tr in read_times], side="right")
        highs = np.searchsorted(t, [tr + 1e-9 for tr in read_times], side="right")
        return [slice(int(lo), int(max(lo, hi))) for lo, hi in zip(lows, highs)]
    return [(t > tr - window - 1e-9) & (t <= tr + 1e-9) for tr in read_times]
