"""Classifying the steady state of the gear oscillator: Poincare section, FFT, Lyapunov exponent, impacts.

* :func:`lyapunov` -- largest Lyapunov exponent [per unit tau] by Benettin's
  method: the variational equation d'' + 2 zeta d' + k(tau) f'(x) d = 0 rides
  along the RK4 trajectory and is renormalised every mesh period.  f is
  continuous (a dead zone, not a jump), so no saltation matrix is needed at
  the contact kinks.
* :func:`poincare_period` -- number of distinct points of the stroboscopic
  section (period-m orbit) or None when they do not repeat.
* :func:`spectrum` -- one-sided amplitude spectrum over whole mesh periods and
  the fraction of power at multiples of Omega.
* :func:`impact_regime` -- no impact / single-sided / double-sided.
* :func:`classify` -- the label from all three.

Pure numerics, no I/O.
"""
from __future__ import annotations

import math

import numpy as np

from harness.paper.oscillator import GearOscillator, rk4, steps_per_period, strobe

#: Lyapunov exponent above which a bounded motion is called chaotic [per unit tau].
CHAOS_THRESHOLD = 0.01
#: Largest period-m orbit recognised from the Poincare section.
MAX_PERIOD = 16


def lyapunov(osc: GearOscillator, y0, settle_periods: int = 200, periods: int = 400,
             per_period: int | None = None) -> dict:
    """Largest Lyapunov exponent of ``osc`` from ``y0``.

    Returns dict: ``exponent`` [1/tau], ``running`` (estimate after each
    renormalisation period), ``state`` (final [x, v]).
    """
    n = per_period or steps_per_period(osc, minimum=256)
    T = osc.period
    h = T / n
    acc, slope = osc.functions()
    y = list(y0)
    if settle_periods:
        _, xs, vs = rk4(osc, y, settle_periods * T, h, every=n * settle_periods)
        y = [xs[-1], vs[-1]]
    t0 = settle_periods * T
    z2 = 2.0 * osc.zeta
    x, v = y
    dx, dv = 1.0, 0.0
    total, running = 0.0, np.empty(periods)
    hh, h6 = 0.5 * h, h / 6.0
    for p in range(periods):
        for i in range(n):
            t = t0 + (p * n + i) * h
            a1 = acc(t, x, v)
            b1 = -z2 * dv - slope(t, x) * dx
            x2, v2, dx2, dv2 = x + hh * v, v + hh * a1, dx + hh * dv, dv + hh * b1
            a2 = acc(t + hh, x2, v2)
            b2 = -z2 * dv2 - slope(t + hh, x2) * dx2
            x3, v3, dx3, dv3 = x + hh * v2, v + hh * a2, dx + hh * dv2, dv + hh * b2
            a3 = acc(t + hh, x3, v3)
            b3 = -z2 * dv3 - slope(t + hh, x3) * dx3
            x4, v4, dx4, dv4 = x + h * v3, v + h * a3, dx + h * dv3, dv + h * b3
            a4 = acc(t + h, x4, v4)
            b4 = -z2 * dv4 - slope(t + h, x4) * dx4
            x, v = x + h6 * (v + 2 * v2 + 2 * v3 + v4), v + h6 * (a1 + 2 * a2 + 2 * a3 + a4)
            dx, dv = dx + h6 * (dv + 2 * dv2 + 2 * dv3 + dv4), dv + h6 * (b1 + 2 * b2 + 2 * b3 + b4)
        norm = math.hypot(dx, dv)
        total += math.log(norm)
        dx, dv = dx / norm, dv / norm
        running[p] = total / ((p + 1) * T)
    return {"exponent": float(running[-1]), "running": running, "state": [x, v]}


def poincare_period(points: np.ndarray, rel_tol: float = 1e-4, max_period: int = MAX_PERIOD) -> int | None:
    """Smallest m <= max_period with p[k+m] == p[k] for every sampled k (within rel_tol of the spread); else None."""
    p = np.asarray(points, float)
    scale = max(float(np.ptp(p[:, 0])), float(np.ptp(p[:, 1])), float(np.abs(p).max()), 1e-12)
    for m in range(1, min(max_period, len(p) // 2) + 1):
        if np.max(np.abs(p[m:] - p[:-m])) <= rel_tol * scale:
            return m
    return None


def spectrum(tau: np.ndarray, x: np.ndarray, Omega: float) -> dict:
    """Amplitude spectrum of x over an integer number of mesh periods (mean removed).

    Returns dict: ``freq`` (in units of Omega), ``amplitude``, ``harmonic_fraction``
    (share of the power in bins at integer multiples of Omega) and ``peaks``
    (the 5 largest lines, in units of Omega).
    """
    tau, x = np.asarray(tau), np.asarray(x, float)
    xs = x[:-1] - np.mean(x[:-1])  # drop the endpoint so the window is whole periods
    n = len(xs)
    dt = tau[1] - tau[0]
    periods = round(n * dt * Omega / (2 * np.pi))
    X = np.fft.rfft(xs) / n
    amp = 2 * np.abs(X)
    freq = np.fft.rfftfreq(n, dt) * 2 * np.pi / Omega
    power = amp ** 2
    harm = (np.arange(len(X)) % max(periods, 1) == 0)
    harm[0] = False
    total = power[1:].sum()
    frac = float(power[harm].sum() / total) if total > 0 else 1.0
    top = np.argsort(-amp[1:])[:5] + 1
    return {"freq": freq, "amplitude": amp, "harmonic_fraction": frac,
            "peaks": [(float(freq[i]), float(amp[i])) for i in top]}


def impact_regime(x: np.ndarray, backlash: float) -> str:
    """'no impact' (never leaves the drive flank), 'single-sided' (enters the gap) or 'double-sided' (reaches the back flank).

    With b = 0 there is no gap: x < 0 is still contact (the preloaded model), so 'no impact'.
    """
    if backlash == 0:
        return "no impact"
    lo = float(np.min(x))
    if lo >= backlash:
        return "no impact"
    return "double-sided" if lo < -backlash else "single-sided"


def classify(osc: GearOscillator, y0, settle_periods: int = 200, sample_periods: int = 128,
             lyap_periods: int = 300) -> dict:
    """Label the steady state reached from ``y0``: periodic-m, quasi-periodic or chaotic.

    Rules: a positive largest Lyapunov exponent (> CHAOS_THRESHOLD) means
    chaotic; else a Poincare section that repeats after m points means
    period-m; else quasi-periodic.  Returns the label with its evidence.
    """
    run = strobe(osc, y0, settle_periods, sample_periods)
    m = poincare_period(run["poincare"])
    spec = spectrum(run["tau"], run["x"], osc.Omega)
    lyap = lyapunov(osc, run["state"], settle_periods=0, periods=lyap_periods)
    lam = lyap["exponent"]
    if lam > CHAOS_THRESHOLD:
        label = "chaotic"
    elif m is not None:
        label = f"period-{m}"
    else:
        label = "quasi-periodic"
    x = run["x"]
    return {"label": label, "lyapunov": lam, "poincare_period": m,
            "harmonic_fraction": spec["harmonic_fraction"], "peaks": spec["peaks"],
            "impacts": impact_regime(x, osc.backlash), "x_min": float(x.min()), "x_max": float(x.max()),
            "amplitude": float((x.max() - x.min()) / 2), "mean": float(x.mean()), "run": run, "spectrum": spec}
