"""Floquet analysis of the linear time-periodic gear oscillator (b = 0).

The homogeneous part of eq. (10) with b = 0,

    x'' + 2 zeta x' + (1 + sum_n k_n cos(n Omega tau + phi_n)) x = 0,

is a damped Mathieu/Hill equation.  Its monodromy matrix M maps [x, x'] at
tau = 0 to tau = T = 2 pi / Omega; the multipliers mu are M's eigenvalues and
the motion is asymptotically stable when every |mu| < 1.  Liouville's formula
gives det M = exp(-2 zeta T) for any stiffness variation, a built-in check.
The forced linear system then has exactly one periodic steady state (period
T), so it cannot be quasi-periodic or chaotic while every |mu| < 1.

Pure numerics; vectorised over many (Omega, k_a) lanes with fixed-step RK4.
"""
from __future__ import annotations

import math

import numpy as np

from harness.paper.oscillator import GearOscillator


def _fundamental(zeta, Omega, k, steps: int, phase=0.0):
    """Fundamental matrices Phi(T) for arrays Omega, k (same shape), single harmonic.

    Integrates Phi' = A(tau) Phi, Phi(0) = I, over one period with ``steps``
    RK4 steps per lane (the step differs per lane: h = T / steps).
    """
    Omega = np.asarray(Omega, float)
    k = np.asarray(k, float)
    T = 2 * np.pi / Omega
    h = T / steps
    z2 = 2.0 * np.asarray(zeta, float)
    # columns: (x, v) of the two fundamental solutions
    x1, v1 = np.ones_like(T), np.zeros_like(T)
    x2, v2 = np.zeros_like(T), np.ones_like(T)

    def acc(t, x, v):
        return -z2 * v - (1.0 + k * np.cos(Omega * t + phase)) * x

    for i in range(steps):
        t = i * h
        out = []
        for x, v in ((x1, v1), (x2, v2)):
            a1 = acc(t, x, v)
            xb, vb = x + 0.5 * h * v, v + 0.5 * h * a1
            a2 = acc(t + 0.5 * h, xb, vb)
            xc, vc = x + 0.5 * h * vb, v + 0.5 * h * a2
            a3 = acc(t + 0.5 * h, xc, vc)
            xd, vd = x + h * vc, v + h * a3
            a4 = acc(t + h, xd, vd)
            out.append((x + h / 6 * (v + 2 * vb + 2 * vc + vd), v + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)))
        (x1, v1), (x2, v2) = out
    M = np.empty(T.shape + (2, 2))
    M[..., 0, 0], M[..., 1, 0], M[..., 0, 1], M[..., 1, 1] = x1, v1, x2, v2
    return M


def monodromy(osc: GearOscillator, steps: int | None = None) -> np.ndarray:
    """Monodromy matrix (2x2) of ``osc``'s homogeneous part (b = 0, first stiffness harmonic only).

    Higher stiffness harmonics are rejected, not ignored.
    """
    if osc.backlash != 0:
        raise ValueError("Floquet analysis needs the linear system: backlash must be 0")
    if any(osc.stiffness[1:]):
        raise ValueError("monodromy supports one stiffness harmonic")
    k = osc.stiffness[0] if osc.stiffness else 0.0
    ph = osc.stiffness_phase[0] if osc.stiffness_phase else 0.0
    n = steps or max(2000, int(math.ceil(osc.period / 0.01)))
    return _fundamental(osc.zeta, osc.Omega, k, n, phase=ph)


def multipliers(M: np.ndarray) -> np.ndarray:
    """Floquet multipliers (eigenvalues of M), largest modulus first."""
    mu = np.linalg.eigvals(M)
    return mu[np.argsort(-np.abs(mu))]


def floquet_exponent(osc: GearOscillator, steps: int | None = None) -> float:
    """Largest characteristic exponent ln|mu_max| / T [per unit tau]; the largest Lyapunov exponent."""
    mu = multipliers(monodromy(osc, steps))
    return float(np.log(np.abs(mu[0])) / osc.period)


def stability_chart(zeta: float, Omegas, kas, steps: int = 1500) -> dict:
    """Largest multiplier modulus over a grid (Ince-Strutt chart with damping).

    Returns dict with ``Omega`` (n), ``k_a`` (m), ``mu_max`` (m x n) and
    ``liouville_error`` (max |det M - exp(-2 zeta T)| / exp(-2 zeta T)).
    ``steps`` RK4 steps per period in every lane: h = T / steps, so small Omega
    gets the coarsest step (2 pi / (Omega steps)).
    """
    W, K = np.meshgrid(np.asarray(Omegas, float), np.asarray(kas, float))
    M = _fundamental(zeta, W, K, steps)
    mu = np.abs(np.linalg.eigvals(M)).max(axis=-1)
    det_ref = np.exp(-2 * zeta * 2 * np.pi / W)
    err = np.abs(np.linalg.det(M) - det_ref) / det_ref
    return {"Omega": np.asarray(Omegas, float), "k_a": np.asarray(kas, float), "mu_max": mu,
            "liouville_error": float(err.max())}
