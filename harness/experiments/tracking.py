"""Tracking experiments on the closed loop: direction reversals and holding at rest (arcsec, s)."""
from __future__ import annotations

import math

import numpy as np

from harness.experiments.positioning import SLOW
from harness.metrics.keys import EXPERIMENT_ALIASES, REVERSAL_DELAY, REVERSAL_RMS, REVERSAL_SPIKE, with_aliases
from harness.metrics.tracking import limit_cycle, reversal_metrics
from harness.servo.loop import LoopConfig, run_loop
from harness.servo.references import sequence, sine_reference, triangle_reference
from harness.units import ARCSEC_PER_RAD

#: Band [arcsec] the tracking error must re-enter to end a reversal's window (else the next reversal ends it).
REVERSAL_BAND_ARCSEC = 1.0


def reversal(master, config: LoopConfig, kind: str = "sine", amplitude: float = math.radians(0.5),
             frequency: float = 0.5, speed: float = 0.02, accel: float = 1.0, cycles: int = 3,
             band: float = REVERSAL_BAND_ARCSEC, progress=None) -> tuple[dict, np.ndarray]:
    """Track a sine or triangle with direction reversals; spike, delay and RMS error in arcsec / s.

    The sine starts from rest, its amplitude faded in over the first period.  Only steady reversals
    count: those after that period, or after the triangle's first reversal.  Each reversal is followed until the tracking error is back inside ``band``
    [arcsec] or until the next reversal (``harness.metrics.tracking.reversal_metrics``);
    ``windows_s`` reports the window used after each reversal and ``window_s``
    the longest of them.
    """
    if kind == "sine":
        ref = sine_reference(amplitude, frequency, ramp=1.0 / frequency)  # from rest, over the first period
        stop = cycles / frequency
        steady = 1.0 / frequency  # after the ramp-in
    elif kind == "triangle":
        ref, stop = triangle_reference(amplitude, speed, accel, cycles)
        steady = 1.5 * amplitude / speed  # after the first reversal
    else:
        raise ValueError(f"reference kind must be 'sine' or 'triangle', not {kind!r}")
    stop = round(math.ceil(stop / config.step) * config.step, 9)
    record = run_loop(master, config, ref, stop, progress=progress)
    m = reversal_metrics(record["time"], record["reference"] * ARCSEC_PER_RAD, record["table.angle"] * ARCSEC_PER_RAD,
                         record["reference_speed"], band=band, steady_from=steady)
    result = {"kind": kind, "amplitude_deg": math.degrees(amplitude), "band_arcsec": band,
              "windows_s": m["windows_s"], "window_s": max(m["windows_s"], default=0.0),
              "reversal_times_s": m["reversal_times_s"], "spikes_arcsec": m["spikes"], "delays_s": m["delays_s"],
              "peak_times_s": m["peak_times_s"], "peak_errors_arcsec": m["peak_errors"],
              REVERSAL_SPIKE: m["spike_max"], REVERSAL_DELAY: m["delay_mean_s"],
              "delay_threshold_arcsec": m["threshold"], REVERSAL_RMS: m["rms_error"]}
    result = with_aliases(result, EXPERIMENT_ALIASES)
    return result, record


def hold_at_rest(master, config: LoopConfig, target: float = 1e-3, settle: float = 1.0, observe: float = 1.0,
                 progress=None) -> tuple[dict, np.ndarray]:
    """Move to ``target``, wait ``settle`` s, then look for a limit cycle over ``observe`` s (arcsec, s)."""
    ref, reads = sequence([(target, settle + observe)], 0.0, *SLOW)
    stop = round(math.ceil(reads[-1] / config.step) * config.step, 9)
    record = run_loop(master, config, ref, stop, progress=progress)
    sel = record["time"] >= reads[-1] - observe
    lc = limit_cycle(record["time"][sel], record["table.angle"][sel] * ARCSEC_PER_RAD, min_amplitude=0.01)
    return {"target_deg": math.degrees(target), "amplitude_arcsec": lc["amplitude"], "period_s": lc["period_s"],
            "limit_cycle": lc["oscillating"],
            "mean_error_arcsec": float(np.mean((target - record["table.angle"][sel]) * ARCSEC_PER_RAD))}, record
