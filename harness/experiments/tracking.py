"""Tracking experiments on the closed loop: direction reversals and holding at rest (arcsec, s)."""
from __future__ import annotations

import math

import numpy as np

from harness.experiments.positioning import SLOW
from harness.metrics.keys import (EXPERIMENT_ALIASES, LOAD_REVERSAL_PEAK, LOAD_REVERSAL_SETTLED, REVERSAL_DELAY,
                                  REVERSAL_RMS, REVERSAL_SPIKE, with_aliases)
from harness.metrics.tracking import limit_cycle, reversal_metrics
from harness.servo.loop import LoopConfig, run_loop
from harness.servo.references import sequence, sine_reference, triangle_reference
from harness.units import ARCSEC_PER_RAD

#: Band [arcsec] the tracking error must re-enter to end a reversal's window (else the next reversal ends it).
REVERSAL_BAND_ARCSEC = 1.0


def total_ratio(params: dict | None = None) -> float:
    """Motor angle per table angle [1] of a drive with FMU parameters ``params`` (``DriveModel.total_ratio``)."""
    from double_worm_drive.constants import drive_constants
    from double_worm_drive.parameters import validate

    k = drive_constants(validate(dict(params or {})))
    return k.i_w * k.rho


def check_reversal_reference(kind: str, amplitude: float, frequency: float = 0.5, speed: float = 0.02,
                             ratio: float = 240.0) -> None:
    """Refuse a reversal reference the drive cannot follow: ``ValueError`` in one line naming the bound.

    ``amplitude`` [rad] at most :data:`~harness.servo.defaults.MAX_AMPLITUDE` (the
    table's travel), and the reference's peak speed [rad/s] (2 pi f A for the sine,
    ``speed`` for the triangle) at most the table's top speed, the motors'
    :data:`~harness.servo.defaults.MOTOR_TOP_SPEED` over the total ``ratio``.
    """
    from harness.servo.defaults import MAX_AMPLITUDE, MOTOR_TOP_SPEED

    if not (math.isfinite(amplitude) and 0.0 < amplitude <= MAX_AMPLITUDE):
        raise ValueError(f"amplitude {math.degrees(amplitude):.6g} deg is outside the table's travel: allowed "
                         f"(0, {math.degrees(MAX_AMPLITUDE):g}] deg, half a revolution either way")
    peak = 2.0 * math.pi * frequency * amplitude if kind == "sine" else speed
    top = MOTOR_TOP_SPEED / ratio
    if not peak <= top:
        raise ValueError(f"the {kind} reference's peak speed {math.degrees(peak):.6g} deg/s exceeds the drive's top "
                         f"speed {math.degrees(top):.6g} deg/s (the motors' 3000 rpm over the total ratio {ratio:.6g}); "
                         "lower the amplitude or the frequency")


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
    if cycles < 2:
        raise ValueError(f"a reversal run needs at least 2 cycles (the first fades in from rest), not {cycles!r}")
    check_reversal_reference(kind, amplitude, frequency, speed, config.total_ratio)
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


#: Servo-on load reversal: table load [N.m] (a cutting torque well inside the double drive's preload
#: capacity 2 |P0| r2 = 1.2 kN.m), its ramp and hold times [s], and the settled-read window [s].
LOAD_TORQUE = 200.0
LOAD_RAMP = 0.05
LOAD_HOLD = 0.3
LOAD_READ = 0.02


def load_reversal(master, config: LoopConfig, torque: float = LOAD_TORQUE, ramp: float = LOAD_RAMP,
                  hold: float = LOAD_HOLD, progress=None) -> tuple[dict, np.ndarray]:
    """Hold the table at its rest position with the servo on while a table load reverses (arcsec, s).

    The load ramps to +T, holds, ramps through zero to -T, holds, and ramps back to zero, as a cutting
    force does when the cut changes direction.  This is what a drive's preload is for: backlash
    compensation moves the set point at a *commanded* reversal, not at a load reversal.  Reports the
    largest |deviation| from the held angle over the run, and the settled angle at +T minus at -T
    (the servo's lost motion under load; a drive with a gap shows at least 2 b / r_b2 semi-closed).
    """
    t_plus = hold + ramp  # the load reaches +T at `ramp` and holds to here
    t_minus = t_plus + 2 * ramp + hold
    stop = t_minus + ramp + hold

    def load(t):
        if t < ramp:
            return torque * t / ramp
        if t < t_plus:
            return torque
        if t < t_plus + 2 * ramp:
            return torque * (1.0 - (t - t_plus) / ramp)
        if t < t_minus:
            return -torque
        if t < t_minus + ramp:
            return -torque * (1.0 - (t - t_minus) / ramp)
        return 0.0

    stop = round(math.ceil(stop / config.step) * config.step, 9)
    record = run_loop(master, config, lambda t: (0.0, 0.0), stop, load=load, progress=progress)
    t = record["time"]
    angle = record["table.angle"] * ARCSEC_PER_RAD
    held = angle[0]

    def settled(t_end):
        return float(np.mean(angle[(t > t_end - LOAD_READ - 1e-9) & (t <= t_end + 1e-9)]))

    plus, minus = settled(t_plus), settled(t_minus)
    result = {"torque_Nm": torque, "ramp_s": ramp, "hold_s": hold,
              LOAD_REVERSAL_PEAK: float(np.max(np.abs(angle - held))), LOAD_REVERSAL_SETTLED: plus - minus,
              "angle_at_plus_arcsec": plus - held, "angle_at_minus_arcsec": minus - held}
    return result, record
