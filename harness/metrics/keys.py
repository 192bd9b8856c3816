"""The JSON and table keys of the reversal metrics: one name per metric, and the old names for one release.

Before release 0.2 the same metric had a name per report: the reversal
experiment wrote ``spike_max_arcsec``, ``delay_mean_s`` and
``rms_error_arcsec``, the sweeps ``spike_arcsec``, ``delay_s`` and
``rms_arcsec``.  Every report now writes the names of :data:`REVERSAL`, and
also the old name of its own report (:func:`with_aliases`) for this release;
docs/results.md ("JSON keys") lists them.
"""
from __future__ import annotations

#: Largest tracking-error peak after a direction reversal [arcsec].
REVERSAL_SPIKE = "reversal_spike_arcsec"
#: Mean time from a reversal until the error passes its threshold [s].
REVERSAL_DELAY = "reversal_delay_s"
#: RMS tracking error over the run [arcsec].
REVERSAL_RMS = "reversal_rms_arcsec"
REVERSAL = (REVERSAL_SPIKE, REVERSAL_DELAY, REVERSAL_RMS)
#: Servo-on load reversal: the largest deviation from the held position while the load reverses [arcsec],
#: and the settled table angle at +T minus at -T [arcsec] (the servo's lost motion under load).
LOAD_REVERSAL_PEAK = "load_reversal_peak_arcsec"
LOAD_REVERSAL_SETTLED = "load_reversal_settled_arcsec"
LOAD_REVERSAL = (LOAD_REVERSAL_PEAK, LOAD_REVERSAL_SETTLED)

#: Deprecated aliases, by report: old key -> canonical key.  Removed in the release after 0.2.
EXPERIMENT_ALIASES = {"spike_max_arcsec": REVERSAL_SPIKE, "delay_mean_s": REVERSAL_DELAY,
                      "rms_error_arcsec": REVERSAL_RMS}
SWEEP_ALIASES = {"spike_arcsec": REVERSAL_SPIKE, "delay_s": REVERSAL_DELAY, "rms_arcsec": REVERSAL_RMS}


def with_aliases(metrics: dict, aliases: dict) -> dict:
    """``metrics`` plus each deprecated alias whose canonical key it has (same value)."""
    out = dict(metrics)
    for old, new in aliases.items():
        if new in metrics:
            out[old] = metrics[new]
    return out
