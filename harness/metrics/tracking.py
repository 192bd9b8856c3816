"""Tracking metrics as pure functions on arrays: reversals, RMS error, limit cycles, step response."""
from __future__ import annotations


import numpy as np


def reversal_times(t, v_ref, threshold: float = 0.0) -> np.ndarray:
    """Times [s] where the reference velocity changes sign (ignoring |v| <= threshold)."""
    t, v = np.asarray(t), np.asarray(v_ref)
    s = np.sign(np.where(np.abs(v) > threshold, v, 0.0))
    idx = np.nonzero(s)[0]
    flips = idx[1:][s[idx[1:]] != s[idx[:-1]]]
    return t[flips]


def reversal_metrics(t, reference, actual, v_ref, band: float = 1.0, threshold: float = 0.5,
                     steady_from: float = -np.inf) -> dict:
    """Spike, delay and RMS error of a tracking run with direction reversals.

    ``reference``/``actual`` are positions, ``v_ref`` the reference velocity.
    Each reversal at t_r is followed until the error is back inside ``band``
    for good, or until the next reversal (or the end of the record): the
    window ends at t_back, the first time after which |error| <= band up to
    the next reversal.  The spike is max |reference - actual| over
    [t_r, t_back] and ``windows_s`` gives each t_back - t_r, so the peak is
    never cut off by a fixed window, and an error that crosses zero on its
    way is followed through.  An error that never leaves the band has a
    window of 0 and its largest value as the spike.  ``peak_times_s`` and
    ``peak_errors`` give the time of each spike and the signed error there
    (the first sample of the largest |error| in the window).  The delay is the time
    from t_r until the actual position has moved ``threshold`` back from its
    extreme in the old direction (a lost-motion dead time: the gap crossing
    and wind-up).  Units are those of the inputs (positions) and seconds.
    Only reversals at or after ``steady_from`` [s] count (the steady ones: a loop still ringing from its
    start is not measured); the RMS error is taken over the same span.
    """
    t, ref, act, v = np.asarray(t), np.asarray(reference), np.asarray(actual), np.asarray(v_ref)
    err = ref - act
    spikes, delays, windows, peak_times, peak_errors = [], [], [], [], []
    times = reversal_times(t, v)
    times = times[times >= steady_from]
    starts = [int(np.searchsorted(t, tr)) for tr in times]
    for i, (tr, k0) in enumerate(zip(times, starts)):
        k_next = starts[i + 1] if i + 1 < len(starts) else len(t)
        seg = np.abs(err[k0:k_next])
        out = np.nonzero(seg > band)[0]
        if not len(seg):
            spikes.append(float("nan"))
            windows.append(0.0)
            peak_times.append(float("nan"))
            peak_errors.append(float("nan"))
        else:
            back = len(seg) - 1 if not len(out) else min(out[-1] + 1, len(seg) - 1)  # first sample of the final stay
            k_peak = k0 + int(np.argmax(seg[:back + 1]))
            spikes.append(float(abs(err[k_peak])))
            windows.append(0.0 if not len(out) else float(t[k0 + back] - tr))
            peak_times.append(float(t[k_peak]))
            peak_errors.append(float(err[k_peak]))
        new_dir = np.sign(v[k0])
        old_extreme = -new_dir * np.maximum.accumulate(-new_dir * act[k0:])
        moved = np.nonzero(new_dir * (act[k0:] - old_extreme) > threshold)[0]
        delays.append(float(t[k0 + moved[0]] - tr) if len(moved) else float("nan"))
    return {"reversal_times_s": times.tolist(), "spikes": spikes, "delays_s": delays, "windows_s": windows,
            "peak_times_s": peak_times, "peak_errors": peak_errors,
            "band": band, "spike_max": max(spikes) if spikes else float("nan"),
            "delay_mean_s": float(np.nanmean(delays)) if np.isfinite(delays).any() else float("nan"),
            "threshold": threshold, "rms_error": float(np.sqrt(np.mean(err[t >= steady_from] ** 2)))}


def limit_cycle(t, x, min_amplitude: float = 0.0) -> dict:
    """Amplitude (half peak-to-peak) and period of a sustained oscillation of ``x`` about its mean.

    The period comes from the mean spacing of the upward crossings of the
    mean; ``oscillating`` is True when there are at least two full cycles
    and the amplitude exceeds ``min_amplitude``.
    """
    t, x = np.asarray(t, dtype=float), np.asarray(x, dtype=float)
    d = x - x.mean()
    amplitude = 0.5 * float(np.ptp(x))
    up = np.nonzero((d[:-1] < 0) & (d[1:] >= 0))[0]
    if len(up) >= 3:
        # interpolate the crossing times
        tc = t[up] - d[up] * (t[up + 1] - t[up]) / (d[up + 1] - d[up])
        period = float(np.mean(np.diff(tc)))
    else:
        period = float("nan")
    return {"amplitude": amplitude, "period_s": period,
            "oscillating": bool(len(up) >= 3 and amplitude > min_amplitude)}


def step_metrics(t, y, target: float, start: float = 0.0) -> dict:
    """Overshoot [%], 2 % settling time and 10-90 % rise time of a step response (python-control's step_info).

    A response that never reaches 90 % of the step has no rise or settling time (NaN) and no overshoot.
    """
    import control as ct

    yn = (np.asarray(y) - start) / (target - start)
    if not np.max(yn) >= 0.9:
        # never reached 90 % of the step: python-control's step_info has no rise time to index
        return {"overshoot_percent": 0.0, "settling_time_s": float("nan"), "rise_time_s": float("nan")}
    info = ct.step_info(yn, timepts=np.asarray(t) - t[0], yfinal=1.0)
    return {"overshoot_percent": float(info["Overshoot"]), "settling_time_s": float(info["SettlingTime"]),
            "rise_time_s": float(info["RiseTime"])}
