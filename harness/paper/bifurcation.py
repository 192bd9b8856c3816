"""Frequency sweeps of the gear oscillator: bifurcation diagrams and up/down frequency-response curves.

Each Omega of a sweep starts from the final state of the previous one
(numerical continuation by simulation), so coexisting branches and the jumps
between them show as a difference between the up and the down sweep.

Pure numerics, no I/O.
"""
from __future__ import annotations

import numpy as np

from harness.paper.oscillator import GearOscillator, strobe
from harness.paper.steady_state import impact_regime, poincare_period


def sweep(osc: GearOscillator, Omegas, y0=(0.0, 0.0), settle_periods: int = 80, sample_periods: int = 48,
          per_period: int | None = None, progress=None) -> list[dict]:
    """Simulate ``osc`` at each Omega in order, continuing from the previous state.

    Per Omega: ``Omega``, ``poincare`` (stroboscopic x samples), ``period``
    (Poincare period m or None), ``amplitude`` (half peak-to-peak of x),
    ``rms`` (of x about its mean), ``x_min``, ``x_max``, ``impacts``, ``state`` (final [x, v]).
    """
    y = list(y0)
    rows = []
    Omegas = list(Omegas)
    for i, W in enumerate(Omegas):
        run = strobe(osc.with_(Omega=float(W)), y, settle_periods, sample_periods, per_period)
        y = run["state"]
        x = run["x"]
        rows.append({"Omega": float(W), "poincare": run["poincare"][:, 0].tolist(),
                     "period": poincare_period(run["poincare"]),
                     "amplitude": float((x.max() - x.min()) / 2), "rms": float(np.std(x)),
                     "x_min": float(x.min()), "x_max": float(x.max()),
                     "impacts": impact_regime(x, osc.backlash), "state": list(y)})
        if progress:
            progress(i + 1, len(Omegas))
    return rows


def up_down(osc: GearOscillator, Omegas, y0=(0.0, 0.0), **kw) -> dict:
    """Up sweep over sorted ``Omegas``, then a down sweep that starts from the up sweep's last state."""
    grid = sorted(float(w) for w in Omegas)
    up = sweep(osc, grid, y0, **kw)
    down = sweep(osc, grid[::-1], up[-1]["state"], **kw)[::-1]
    return {"up": up, "down": down}


def hysteresis(result: dict, rel: float = 0.05) -> list[float]:
    """Omegas where the up and down sweeps settle on different branches (amplitudes differ by > rel)."""
    out = []
    for u, d in zip(result["up"], result["down"]):
        a, b = u["amplitude"], d["amplitude"]
        if abs(a - b) > rel * max(a, b, 1e-12):
            out.append(u["Omega"])
    return out
