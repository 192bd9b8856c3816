"""Figures of the paper reproduction (PNG, Agg backend).  Data come from :mod:`harness.paper.study`.

Every quantity of eq. (10) is dimensionless: x = (delta - eps) / l, the time
tau = omega_0 t, the frequency ratio Omega = omega_e / omega_0; the axes say
so with ``[-]``.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

#: Unit mark of a dimensionless axis, and the axis labels of eq. (10)'s quantities.
DIMLESS = " [\u2013]"
TAU = r"$\tau = \omega_0 t$" + DIMLESS
OMEGA = r"$\Omega = \omega_e / \omega_0$" + DIMLESS
X = r"$x$" + DIMLESS
V = r"$x' = dx/d\tau$" + DIMLESS


def _save(fig, path: Path) -> Path:
    """Lay out, write the PNG and close; returns ``path``."""
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def fig4(sol: dict, path: Path, tau_max: float = 400.0) -> Path:
    """Paper Fig. 4: x(tau) and x'(tau) at the paper's parameters, RK4 with the DOP853 reference."""
    tau = sol["tau"]
    m = tau <= tau_max
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    for ax, key, label in ((axes[0], "x", X), (axes[1], "v", V)):
        ax.plot(tau[m], sol[key][m], lw=0.8, label=f"RK4, h = {sol['h']:g}")
        ax.plot(tau[m][::25], sol[key + "_ref"][m][::25], ".", ms=2, color="k", label="DOP853 reference")
        ax.set_ylabel(label)
        ax.legend(fontsize=8, loc="lower right")
    axes[1].set_xlabel(TAU)
    axes[0].set_title(rf"Fig. 4 regenerated: $\zeta$ = 0.05, $k_a$ = 0.1, $\Omega$ = 0.043 "
                      f"(RK4 error {sol['error']:.1e})")
    return _save(fig, path)


def family(runs: list[tuple[str, dict]], path: Path, title: str, tau_max: float = 400.0) -> Path:
    """Figs. 5 and 6: x(tau) for a parameter family, one panel each, with the periodic steady state."""
    fig, axes = plt.subplots(len(runs), 1, figsize=(8, 1.9 * len(runs) + 0.8), sharex=True)
    for ax, (label, m) in zip(axes, runs):
        sel = m["tau"] <= tau_max
        ax.plot(m["tau"][sel], m["x"][sel], lw=0.8, label="x")
        ax.plot(m["tau"][sel], m["x_ss"][sel], "--", lw=0.8, color="tab:red", label="periodic steady state")
        if m.get("transient_duration"):
            ax.axvline(m["transient_duration"], color="grey", lw=0.6)
        ax.set_ylabel(X)
        ax.set_title(label, loc="left", fontsize=9, pad=3)
    axes[0].legend(fontsize=7, loc="lower right")
    axes[-1].set_xlabel(TAU + "   (grey line: end of the transient, 1 % band)")
    axes[0].set_title(title)
    return _save(fig, path)


def floquet_chart(study: dict, path: Path) -> Path:
    """Ince-Strutt-type chart: log10 of the largest multiplier modulus over (Omega, k_a); |mu| = 1 contour."""
    ch = study["chart"]
    W, K, mu = ch["Omega"], ch["k_a"], ch["mu_max"]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    pc = ax.pcolormesh(W, K, np.log10(mu), shading="auto", cmap="viridis", vmin=-3, vmax=1)
    ax.contour(W, K, mu, levels=[1.0], colors="r", linewidths=1.2)
    ax.set_xscale("log")
    fig.colorbar(pc, ax=ax, label=r"$\log_{10} |\mu|_{max}$" + DIMLESS + r"  (red: $|\mu|$ = 1, unstable inside)")
    for p in study["points"]:
        ax.plot(p["Omega"], p["k_a"], "w^" if p["k_a"] != 0.1 else "r*", ms=7 if p["k_a"] != 0.1 else 12)
    ax.annotate("paper (Table 1) and Table 4 points", (study["points"][0]["Omega"], 0.45), color="w", fontsize=8)
    ax.set_xlabel(OMEGA)
    ax.set_ylabel(r"$k_a = k_n / k_m$" + DIMLESS)
    ax.set_title(r"Floquet stability of $x'' + 2\zeta x' + (1 + k_a \cos\Omega\tau)\, x = 0$, "
                 rf"$\zeta$ = {study['zeta']:.2f}  (star: paper point; triangles: Table 4)", fontsize=10)
    return _save(fig, path)


def bifurcation_diagram(case: dict, path: Path, title: str) -> Path:
    """Stroboscopic x per Omega (up: blue, down: red) for the conventional and the preloaded case."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    for ax, kind in zip(axes, ("conventional", "preloaded")):
        for sweep_name, color, dx in (("up", "tab:blue", -0.002), ("down", "tab:red", 0.002)):
            for r in case[kind][sweep_name]:
                ax.plot([r["Omega"] + dx] * len(r["poincare"]), r["poincare"], ".", color=color, ms=1.5, mew=0,
                        alpha=0.6)
                ax.plot(r["Omega"] + dx, r["poincare"][-1], ".", color=color, ms=2.5)
        ax.set_ylabel(r"$x(\tau = kT)$" + DIMLESS)
        ax.set_title(f"{kind}", fontsize=9, loc="left")
    axes[0].legend([plt.Line2D([], [], ls="", marker="o", color=c, ms=4) for c in ("tab:blue", "tab:red")],
                   ["up sweep", "down sweep"], fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0),
                   borderaxespad=0.0)
    axes[-1].set_xlabel(OMEGA)
    fig.suptitle(title, fontsize=10)
    return _save(fig, path)


def frequency_response(case: dict, path: Path, title: str) -> Path:
    """Half peak-to-peak amplitude of x against Omega, up and down sweeps, with the impact regime."""
    fig, ax = plt.subplots(figsize=(8, 4.5))
    marks = {"no impact": "o", "single-sided": "s", "double-sided": "x"}
    for kind, ls in (("conventional", "-"), ("preloaded", ":")):
        for sweep_name, color in (("up", "tab:blue"), ("down", "tab:red")):
            rows = case[kind][sweep_name]
            W = [r["Omega"] for r in rows]
            A = [r["amplitude"] for r in rows]
            ax.plot(W, A, ls, color=color, lw=1, label=f"{kind}, {sweep_name}")
            for r in rows:
                ax.plot(r["Omega"], r["amplitude"], marks[r["impacts"]], color=color, ms=3, mfc="none")
    ax.set_yscale("log")
    ax.set_xlabel(OMEGA)
    ax.set_ylabel(r"amplitude $(x_{max} - x_{min}) / 2$" + DIMLESS)
    ax.set_title(title, fontsize=9)
    handles, labels = ax.get_legend_handles_labels()
    handles += [plt.Line2D([], [], ls="", marker=m, color="0.3", mfc="none", ms=5) for m in marks.values()]
    labels += [f"impacts: {k}" for k in marks]
    ax.legend(handles, labels, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    return _save(fig, path)


def lyapunov_plot(rows: list[dict], path: Path) -> Path:
    """Largest Lyapunov exponent [1/tau] against Omega, conventional and preloaded."""
    fig, ax = plt.subplots(figsize=(8, 3.5))
    for kind, color in (("conventional", "tab:blue"), ("preloaded", "tab:green")):
        r = [q for q in rows if q["kind"] == kind]
        ax.plot([q["Omega"] for q in r], [q["exponent"] for q in r], "o-", ms=3, color=color, label=kind)
    ax.axhline(0, color="grey", lw=0.6)
    ax.set_xlabel(OMEGA)
    ax.set_ylabel(r"largest Lyapunov exponent [1/$\tau$]")
    ax.set_title("Strong-excitation clearance oscillator: chaos (> 0) vs the preloaded case", fontsize=9)
    ax.legend(fontsize=8)
    return _save(fig, path)


def section_plot(points: dict, path: Path, title: str) -> Path:
    """Phase portrait, Poincare section and spectrum for each labelled operating point."""
    n = len(points)
    fig, axes = plt.subplots(n, 3, figsize=(11, 3.0 * n))
    axes = np.atleast_2d(axes)
    for row, (name, p) in zip(axes, points.items()):
        c = p["classification"]
        k = len(p["tau"]) // 4
        row[0].plot(p["x"][-k:], p["v"][-k:], lw=0.3)
        row[0].set_xlabel(X)
        row[0].set_ylabel(V)
        row[0].set_title(f"{name}: phase portrait", fontsize=9)
        row[1].plot(p["poincare"][:, 0], p["poincare"][:, 1], ".", ms=3)
        row[1].set_xlim(row[0].get_xlim())  # the section in the frame of the orbit: a period-1 orbit is one dot
        row[1].set_ylim(row[0].get_ylim())
        row[1].set_xlabel(r"$x(kT)$" + DIMLESS)
        row[1].set_ylabel(r"$x'(kT)$" + DIMLESS)
        row[1].set_title(rf"Poincare section: {c['label']}, $\lambda$ = {c['lyapunov']:+.3f}", fontsize=9)
        row[2].semilogy(p["freq"], p["amplitude"] + 1e-12, lw=0.6)
        row[2].set_xlim(0, 4.2)  # the 4th harmonic inside the frame
        row[2].set_xlabel(r"frequency / $\Omega$" + DIMLESS)
        row[2].set_ylabel(r"amplitude of $x$" + DIMLESS)
        row[2].set_title(rf"FFT: {100 * c['harmonic_fraction']:.1f} % of power at $n\Omega$", fontsize=9)
    fig.suptitle(title, fontsize=10)
    return _save(fig, path)


def dimensional_plot(dim: dict, path: Path) -> Path:
    """The multi-DOF model at the three operating points."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 8))
    p = dim["paper"]
    axes[0].plot(p["tau"], p["x_model"], lw=0.8, label="DriveModel (paper preset, one mesh)")
    axes[0].plot(p["tau"][::20], p["x_eq10"][::20], ".", ms=2, color="k", label="eq. (10), DOP853")
    axes[0].set_title(f"paper point: model vs eq. (10), max error {p['error']:.1e} of max |x|", fontsize=9)
    axes[0].set_ylabel(X)
    axes[0].set_xlabel(TAU)
    axes[0].legend(fontsize=7)
    for ax, key in zip(axes[1:], ("conventional", "preloaded")):
        q = dim[key]
        k = min(len(q["tau"]), 128 * 30)
        ax.plot(q["tau"][:k], q["x"][:k], lw=0.6)
        for b in (1, -1):
            ax.axhline(b * q["dimensionless"]["b"], color="r", lw=0.6)
        ax.set_title(f"{key}: mean mesh force {q['mean_force']:.0f} N, {q['speed'] * 60 / (2 * np.pi):.0f} r/min, "
                     f"{q['impacts']}, $\\lambda$ = {q['lyapunov']:+.3f} "
                     f"(dimensionless model {q['reference']['lyapunov']:+.3f})",
                     fontsize=8)
        ax.set_ylabel(r"$x = (\delta - \varepsilon) / l$" + DIMLESS)
    axes[-1].set_xlabel(TAU + r"   (red: flanks at $\pm b$)")
    return _save(fig, path)
