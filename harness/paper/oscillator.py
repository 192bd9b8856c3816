"""The dimensionless single-mesh gear oscillator of the paper's eq. (10), generalised.

The paper: "Nonlinear Dynamic Characteristics of a Double Worm Gear Anti-Backlash Drive Mechanism".

    x'' + 2 zeta x' + k(tau) f(x) = f0 + F(tau)

    k(tau) = 1 + sum_n k_n cos(n Omega tau + phi_k,n)          (mesh stiffness / k_m)
    F(tau) = sum_n e_n w_n sin(n Omega tau + phi_e,n)            (STE excitation)
    f(x)   = x - b (x > b),  0 (|x| <= b),  x + b (x < -b)       (dead zone, half-gap b)

with w_n = (n Omega)^2 (``ste_weight="inertial"``, what -m_e eps'' gives) or
w_n = Omega^2 (``"paper"``, eq. (10) as printed).  Everything is dimensionless:
tau = omega_0 t, x = u / l.  With b = 0 the equation is linear time-periodic.

Pure numerics: no FMI, no I/O.  The fixed-step RK4 loop is scalar Python on
purpose (the paper used fixed-step RK4; the references are scipy's adaptive
solvers in :func:`reference`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.integrate import solve_ivp


@dataclass(frozen=True)
class GearOscillator:
    """Parameters of the dimensionless oscillator (all dimensionless).

    zeta: damping ratio; Omega: mesh frequency / omega_0; f0: mean load;
    stiffness: k_n per harmonic n = 1, 2, ...; stiffness_phase: phi_k,n [rad];
    ste: e_n per harmonic; ste_phase: phi_e,n [rad]; ste_weight: "inertial" or
    "paper"; backlash: half-gap b (0: no gap, the paper's preloaded case).
    """

    zeta: float
    Omega: float
    f0: float = 0.0
    stiffness: tuple = ()
    stiffness_phase: tuple = ()
    ste: tuple = ()
    ste_phase: tuple = ()
    ste_weight: str = "inertial"
    backlash: float = 0.0

    def __post_init__(self):
        if self.ste_weight not in ("inertial", "paper"):
            raise ValueError(f"ste_weight must be 'inertial' or 'paper', got {self.ste_weight!r}")
        if not (self.Omega > 0 and math.isfinite(self.Omega)):
            raise ValueError(f"Omega must be positive and finite, got {self.Omega}")
        if self.backlash < 0:
            raise ValueError(f"backlash must be >= 0, got {self.backlash}")

    def with_(self, **changes) -> "GearOscillator":
        """A copy with some fields changed."""
        return replace(self, **changes)

    @property
    def period(self) -> float:
        """Mesh (forcing) period T = 2 pi / Omega."""
        return 2 * math.pi / self.Omega

    def _terms(self):
        W = self.Omega
        kc = [(a, (n + 1) * W, _at(self.stiffness_phase, n)) for n, a in enumerate(self.stiffness) if a]
        fe = []
        for n, e in enumerate(self.ste):
            if e:
                w = ((n + 1) * W) ** 2 if self.ste_weight == "inertial" else W * W
                fe.append((e * w, (n + 1) * W, _at(self.ste_phase, n)))
        return kc, fe

    def stiffness_at(self, tau):
        """k(tau) = 1 + sum k_n cos(n Omega tau + phi) (scalar or array)."""
        kc, _ = self._terms()
        return 1.0 + sum(a * np.cos(w * np.asarray(tau) + p) for a, w, p in kc)

    def excitation_at(self, tau):
        """F(tau), the STE excitation (scalar or array)."""
        _, fe = self._terms()
        return sum((a * np.sin(w * np.asarray(tau) + p) for a, w, p in fe), np.zeros_like(np.asarray(tau, float)))

    def functions(self):
        """Fast scalar callables (acc(tau, x, v), slope(tau, x)) for the integrators.

        acc is x''; slope is k(tau) f'(x), the stiffness seen by a perturbation.
        """
        kc, fe = self._terms()
        z2, f0, b = 2.0 * self.zeta, self.f0, self.backlash
        cos, sin = math.cos, math.sin

        def k_of(t):
            k = 1.0
            for a, w, p in kc:
                k += a * cos(w * t + p)
            return k

        def acc(t, x, v):
            if x > b:
                fx = x - b
            elif x < -b:
                fx = x + b
            else:
                fx = 0.0
            F = f0
            for a, w, p in fe:
                F += a * sin(w * t + p)
            return F - z2 * v - k_of(t) * fx

        def slope(t, x):
            return k_of(t) if (x > b or x < -b or b == 0.0) else 0.0

        return acc, slope

    def rhs(self, tau, y):
        """First-order form [x', x''] for scipy."""
        acc, _ = self.functions()
        return [y[1], acc(tau, y[0], y[1])]


def _at(seq, n, default=0.0):
    return seq[n] if n < len(seq) else default


def steps_per_period(osc: GearOscillator, minimum: int = 128, max_h: float = 0.05) -> int:
    """Fixed RK4 steps per mesh period: at least ``minimum`` and h <= max_h (h omega_0 in natural units)."""
    return max(minimum, int(math.ceil(osc.period / max_h)))


def rk4(osc: GearOscillator, y0, tau_end: float, h: float, tau0: float = 0.0, every: int = 1):
    """Fixed-step classical RK4 from tau0 to tau_end; returns (tau, x, v) sampled every ``every`` steps.

    The step is shortened so that an integer number of steps ends exactly at tau_end.
    """
    n = max(1, int(math.ceil((tau_end - tau0) / h - 1e-9)))
    h = (tau_end - tau0) / n
    acc, _ = osc.functions()
    x, v = float(y0[0]), float(y0[1])
    m = n // every + 1
    ts, xs, vs = np.empty(m), np.empty(m), np.empty(m)
    ts[0], xs[0], vs[0] = tau0, x, v
    j, hh, h6 = 1, 0.5 * h, h / 6.0
    for i in range(1, n + 1):
        t = tau0 + (i - 1) * h
        a1 = acc(t, x, v)
        x2, v2 = x + hh * v, v + hh * a1
        a2 = acc(t + hh, x2, v2)
        x3, v3 = x + hh * v2, v + hh * a2
        a3 = acc(t + hh, x3, v3)
        x4, v4 = x + h * v3, v + h * a3
        a4 = acc(t + h, x4, v4)
        x += h6 * (v + 2 * v2 + 2 * v3 + v4)
        v += h6 * (a1 + 2 * a2 + 2 * a3 + a4)
        if i % every == 0 and j < m:
            ts[j], xs[j], vs[j] = tau0 + i * h, x, v
            j += 1
    return ts[:j], xs[:j], vs[:j]


def reference(osc: GearOscillator, y0, tau_eval, rtol: float = 1e-11, atol: float = 1e-11,
              method: str = "DOP853"):
    """Adaptive scipy solution at ``tau_eval`` (array); returns (x, v)."""
    tau_eval = np.asarray(tau_eval, float)
    acc, _ = osc.functions()
    sol = solve_ivp(lambda t, y: [y[1], acc(t, y[0], y[1])], (tau_eval[0], tau_eval[-1]), list(y0),
                    t_eval=tau_eval, method=method, rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"reference solver failed: {sol.message}")
    return sol.y[0], sol.y[1]


def strobe(osc: GearOscillator, y0, settle_periods: int, sample_periods: int, per_period: int | None = None,
           tau0: float = 0.0):
    """Integrate ``settle_periods`` then ``sample_periods`` mesh periods with RK4.

    Returns dict: ``tau``, ``x``, ``v`` over the sampled periods (``per_period``
    samples each, endpoints included), ``poincare`` (x, v at tau0 + k T, one
    per sampled period) and ``state`` (the final [x, v], for continuation).
    """
    n = per_period or steps_per_period(osc)
    T, h = osc.period, osc.period / n
    y = list(y0)
    if settle_periods:
        _, xs, vs = rk4(osc, y, tau0 + settle_periods * T, h, tau0=tau0, every=n * settle_periods)
        y = [xs[-1], vs[-1]]
    t1 = tau0 + settle_periods * T
    ts, xs, vs = rk4(osc, y, t1 + sample_periods * T, h, tau0=t1)
    idx = np.arange(0, len(ts), n)
    return {"tau": ts, "x": xs, "v": vs, "poincare": np.column_stack([xs[idx], vs[idx]]),
            "state": [float(xs[-1]), float(vs[-1])], "per_period": n}
