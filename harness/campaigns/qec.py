"""Quadrant-error compensation commissioned as on a CNC: tuned at one reversal acceleration, scored at others.

A machine builder sets the 840D's quadrant-error compensation (K3 section 5.6:
an injection of ``qec_amplitude`` [rad/s] into the speed set point at each
reversal, decaying with ``qec_time`` [s]) from circularity tests at one feed, and
then checks it at others: a compensation that only fits the commissioning run is
overfitted.  :func:`commission_qec` does the same on the co-simulation:

1. the sine reversal of :func:`harness.experiments.tracking.reversal` at one
   amplitude and frequency, i.e. one reversal acceleration a = A (2 pi f)^2
   [rad/s^2], run for every (amplitude, decay time) of a grid (the grid includes
   no injection);
2. the pair with the smallest steady reversal spike [arcsec] is the commissioned
   compensation;
3. the spike without and with it at the other frequencies (other accelerations)
   shows whether it carries over.

The industrial servo only (the baselines have no quadrant-error compensation).
"""
from __future__ import annotations

import dataclasses
import math

from harness.cosim.master import Master
from harness.experiments.positioning import commission
from harness.experiments.tracking import check_reversal_reference, reversal
from harness.metrics.keys import REVERSAL_SPIKE
from harness.servo.defaults import (QEC_AMPLITUDES, QEC_COMMISSION_AMPLITUDE, QEC_COMMISSION_FREQUENCY,
                                     QEC_SCORE_FREQUENCIES, QEC_TIMES)
from harness.servo.drives import make_config

def reversal_acceleration(amplitude: float, frequency: float) -> float:
    """Reference acceleration at a sine's reversal, A (2 pi f)^2 [rad/s^2]."""
    return amplitude * (2.0 * math.pi * frequency) ** 2


def _spike(master, config, amplitude: float, frequency: float, qec: tuple[float, float], cycles: int) -> float:
    servo = dataclasses.replace(config.servo, qec_amplitude=qec[0], qec_time=qec[1])
    result, _record = reversal(master, dataclasses.replace(config, servo=servo), "sine", amplitude, frequency,
                               cycles=cycles)
    return result[REVERSAL_SPIKE]


def commission_qec(drive: str, loop: str, fmu, amplitudes=QEC_AMPLITUDES, times=QEC_TIMES,
                   amplitude: float = QEC_COMMISSION_AMPLITUDE, frequency: float = QEC_COMMISSION_FREQUENCY,
                   score_frequencies=QEC_SCORE_FREQUENCIES, cycles: int = 3, params: dict | None = None,
                   progress=None) -> dict:
    """Grid the compensation at one reversal acceleration, pick the smallest spike, score it at the others.

    Returns ``{"drive", "loop", "commissioning": {...}, "grid": [rows], "best": {...},
    "scored": [rows]}``: grid rows hold ``qec_amplitude_rad_s``, ``qec_time_s`` and the steady
    ``reversal_spike_arcsec``; scored rows the frequency, its reversal acceleration and the spike
    without and with the commissioned compensation.
    """
    if not amplitudes or not times:
        raise ValueError("the compensation grid needs at least one amplitude and one decay time")
    for name, values in (("amplitude", amplitudes), ("decay time", times)):
        if any(not (math.isfinite(v) and v >= 0.0) for v in values):
            raise ValueError(f"every quadrant-error {name} must be finite and >= 0, not {list(values)!r}")
    for f in (frequency, *score_frequencies):  # every reference is checked before the first run
        check_reversal_reference("sine", amplitude, f)
    config = make_config(drive, loop, overrides=params)
    pairs = [(0.0, times[0])] if 0.0 in amplitudes else []
    pairs += [(a, t) for a in amplitudes if a != 0.0 for t in times]
    grid = []
    with Master(fmu) as master:
        config = commission(master, config)  # a -bc drive's backlash compensation first, as at commissioning
        for i, pair in enumerate(pairs):
            grid.append({"qec_amplitude_rad_s": pair[0], "qec_time_s": pair[1],
                         REVERSAL_SPIKE: _spike(master, config, amplitude, frequency, pair, cycles)})
            if progress is not None:
                progress(i + 1, len(pairs) + 2 * len(score_frequencies))
        best = min(grid, key=lambda row: row[REVERSAL_SPIKE])
        chosen = (best["qec_amplitude_rad_s"], best["qec_time_s"])
        scored = []
        for j, f in enumerate(score_frequencies):
            scored.append({"frequency_Hz": f, "reversal_acceleration_rad_s2": reversal_acceleration(amplitude, f),
                           "spike_without_arcsec": _spike(master, config, amplitude, f, (0.0, times[0]), cycles),
                           "spike_with_arcsec": _spike(master, config, amplitude, f, chosen, cycles)})
            if progress is not None:
                progress(len(pairs) + 2 * (j + 1), len(pairs) + 2 * len(score_frequencies))
    return {"drive": drive, "loop": loop,
            "commissioning": {"amplitude_deg": math.degrees(amplitude), "frequency_Hz": frequency,
                              "reversal_acceleration_rad_s2": reversal_acceleration(amplitude, frequency),
                              "cycles": cycles},
            "grid": grid, "best": dict(best), "scored": scored}


def qec_rows(result: dict) -> list[str]:
    """Markdown lines of a :func:`commission_qec` result: the grid's best and the scoring table."""
    c, best = result["commissioning"], result["best"]
    none = next((r[REVERSAL_SPIKE] for r in result["grid"] if r["qec_amplitude_rad_s"] == 0.0), None)
    lines = [f"## Quadrant-error compensation: {result['drive']}, {result['loop']}-closed", "",
             f"Commissioned on a {c['amplitude_deg']:g} deg sine at {c['frequency_Hz']:g} Hz (reversal acceleration "
             f"{c['reversal_acceleration_rad_s2']:.4g} rad/s2), {len(result['grid'])} grid runs: amplitude "
             f"{best['qec_amplitude_rad_s']:g} rad/s, decay {best['qec_time_s']:g} s, spike "
             f"{best[REVERSAL_SPIKE]:.2f} arcsec" + ("" if none is None else f" (none: {none:.2f} arcsec)") + ".", "",
             "| frequency Hz | reversal accel. rad/s2 | spike without | spike with |", "|---|---|---|---|"]
    lines += [f"| {r['frequency_Hz']:g} | {r['reversal_acceleration_rad_s2']:.4g} | {r['spike_without_arcsec']:.2f} | "
              f"{r['spike_with_arcsec']:.2f} |" for r in result["scored"]]
    return lines
