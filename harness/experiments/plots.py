"""Matplotlib figures of the experiments (PNG files; the Agg backend, no display needed)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def iso230_plot(result: dict, path: Path, title: str = "") -> Path:
    """ISO 230-2 report plot: mean deviation per direction with +-2s bands against target."""
    t = np.asarray(result["targets_deg"])
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for key, s_key, label, color in (("mean_up", "s_up", "approach +", "tab:blue"),
                                     ("mean_down", "s_down", "approach -", "tab:red")):
        m, s = np.asarray(result[key]), np.asarray(result[s_key])
        ax.plot(t, m, "o-", color=color, label=f"mean deviation, {label}")
        ax.fill_between(t, m - 2 * s, m + 2 * s, color=color, alpha=0.2, label=f"+-2s, {label}")
    ax.plot(t, result["mean"], "k--", lw=1, label="mean bidirectional")
    ax.axhline(0.0, color="grey", lw=0.5)
    ax.set_xlabel("target [deg]")
    ax.set_ylabel("deviation [arcsec]")
    ax.set_title(title or "ISO 230-2 bidirectional positioning")
    text = (f"A = {result['A']:.2f}\"   E = {result['E']:.2f}\"   M = {result['M']:.2f}\"   "
            f"R = {result['R']:.2f}\"   B = {result['B']:.2f}\"")
    ax.text(0.01, 0.02, text, transform=ax.transAxes, fontsize=9)
    ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def lost_motion_plot(result: dict, path: Path, title: str = "") -> Path:
    """Offsets after approaches from each side, per position."""
    fig, ax = plt.subplots(figsize=(7, 4))
    pos = np.asarray(result["positions_deg"])
    for key, label, marker in (("offsets_plus_side_arcsec", "from the + side", "v"),
                               ("offsets_minus_side_arcsec", "from the - side", "^")):
        for p, vals in zip(pos, result[key]):
            ax.plot([p] * len(vals), vals, marker, color="tab:red" if "plus" in key else "tab:blue",
                    label=label if p == pos[0] else None)
    ax.axhline(0.0, color="grey", lw=0.5)
    ax.set_xlabel("position [deg]")
    ax.set_ylabel("table angle - target [arcsec]")
    ax.set_title(title or f"lost motion {result['lost_motion_arcsec']:.3f} arcsec")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def time_plot(record: np.ndarray, path: Path, names=("reference", "table.angle"), scale: float = 1.0,
              ylabel: str = "", title: str = "") -> Path:
    """Time histories of ``names`` from a co-simulation record."""
    fig, ax = plt.subplots(figsize=(8, 4))
    for name in names:
        ax.plot(record["time"], record[name] * scale, label=name, lw=1)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def preload_plot(result: dict, path: Path) -> Path:
    """Lost motion against assembly preload, with the analytic minimum preload marked."""
    rows = result["rows"]
    f0 = [r["preload_N"] for r in rows]
    lm = [r["lost_motion_arcsec"] for r in rows]
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(f0, lm, "o-", label="lost motion (peak-to-peak beyond elastic)")
    for r in rows:
        if r["mesh_separated"]:
            ax.plot(r["preload_N"], r["lost_motion_arcsec"], "rx", ms=10)
    ax.axhline(result["threshold_arcsec"], color="grey", ls=":", label="threshold")
    ax.axvline(result["analytic_preload_N"], color="k", ls="--", label="analytic minimum preload")
    ax.set_xlabel("preload assembly force [N]")
    ax.set_ylabel("lost motion [arcsec]")
    ax.set_title(f"load {result['steady_load_Nm']:g} +- {result['disturbance_Nm']:g} N.m "
                 f"(x: a mesh left its flank)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def matrix_plot(rows: list[dict], path: Path, title: str = "") -> Path:
    """Comparison matrix as grouped bars per cell: |lost motion|, reversal spike, RMS, ISO A (arcsec, log scale)."""
    ok = [r for r in rows if r["status"] == "ok"]
    metrics = [("lost_motion_arcsec", "|lost motion|"), ("reversal_spike_arcsec", "reversal spike"),
               ("reversal_rms_arcsec", "reversal RMS")]
    if any("iso_A_arcsec" in r for r in ok):
        metrics.append(("iso_A_arcsec", "ISO 230-2 A"))
    x = np.arange(len(ok))
    width = 0.8 / len(metrics)
    fig, ax = plt.subplots(figsize=(max(6.0, 0.8 * len(ok) + 2), 4.5))
    for i, (key, label) in enumerate(metrics):
        vals = [max(abs(r.get(key, np.nan)), 1e-3) for r in ok]
        ax.bar(x + (i - (len(metrics) - 1) / 2) * width, vals, width, label=label)
    ax.set_yscale("log")
    ax.set_xticks(x, [f"{r['drive']}\n{r['loop']}" for r in ok], fontsize=8)
    ax.set_ylabel("arcsec at the table")
    ax.set_title(title or "Comparison matrix")
    ax.legend(fontsize=8)
    ax.grid(True, axis="y", which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def limit_cycle_heatmap(results: list[dict], path: Path, metric: str = "m.rest_amplitude_arcsec") -> Path:
    """Heatmap of a rest-experiment metric over (Kp, Ki) per drive, with the linear stability region outlined.

    ``results``: :func:`harness.campaigns.tuning.limit_cycle_map` outputs.  Cells the
    linear model calls unstable are hatched; cells with a detected limit cycle
    (column ``limit_cycle``) carry an 'x'; the linear design (scales 1, 1) is ringed.
    """
    fig, axes = plt.subplots(1, len(results), figsize=(5.2 * len(results), 4.4), squeeze=False)
    vmax = max(float(np.nanmax(np.abs(r["table"][metric].astype(float)))) for r in results) or 1.0
    for ax, r in zip(axes[0], results):
        t = r["table"]
        sp, si = r["kp_scales"], r["ki_scales"]
        z = np.full((len(si), len(sp)), np.nan)
        stable = np.zeros_like(z, dtype=bool)
        cyc = np.zeros_like(z, dtype=bool)
        for n, (_, row) in enumerate(t.iterrows()):
            i, j = n % len(si), n // len(si)
            z[i, j] = float(row[metric]) if row["status"] == "ok" else np.nan
            stable[i, j] = bool(row["lin.stable"])
            cyc[i, j] = bool(row["limit_cycle"])
        pc = ax.pcolormesh(np.arange(len(sp) + 1), np.arange(len(si) + 1), np.log10(np.maximum(z, 1e-3)),
                           cmap="magma", vmin=-3, vmax=np.log10(vmax), shading="flat")
        ax.contourf(np.arange(len(sp)) + 0.5, np.arange(len(si)) + 0.5, (~stable).astype(float), levels=[0.5, 1.5],
                    hatches=["///"], colors="none")
        ax.contour(np.arange(len(sp)) + 0.5, np.arange(len(si)) + 0.5, stable.astype(float), levels=[0.5],
                   colors="c", linewidths=1.5)
        for i in range(len(si)):
            for j in range(len(sp)):
                if cyc[i, j]:
                    ax.text(j + 0.5, i + 0.5, "x", ha="center", va="center", color="w", fontsize=10)
        if 1.0 in sp and 1.0 in si:
            ax.plot(sp.index(1.0) + 0.5, si.index(1.0) + 0.5, "o", mfc="none", mec="c", ms=14)
        d = r["design"]
        ax.set_xticks(np.arange(len(sp)) + 0.5, [f"{s:g}" for s in sp])
        ax.set_yticks(np.arange(len(si)) + 0.5, [f"{s:g}" for s in si])
        ax.set_xlabel(f"{r['kp']} / {d['gains'][r['kp']]:.3g}")
        ax.set_ylabel(f"{r['ki']} / {d['gains'][r['ki']]:.3g}")
        s = r["summary"]
        bw = s["max_bandwidth_without_limit_cycle_rad_s"]
        bw_text = "none" if not np.isfinite(bw) else f"{bw:.0f} rad/s"
        ax.set_title(f"{d['drive']} ({d['loop']}, {d['controller']}): {s['limit_cycles']} of {s['points']} points "
                     f"hunt\nlargest linear bandwidth without a limit cycle: {bw_text}", fontsize=9)
        fig.colorbar(pc, ax=ax, label="log10 rest amplitude [arcsec]")
    thr = results[0]["summary"]["threshold_arcsec"]
    fig.suptitle(f"x: limit cycle in co-simulation (> {thr:g} arcsec); hatched: linear model unstable; "
                 "cyan: linear stability boundary; ring: linear design", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
