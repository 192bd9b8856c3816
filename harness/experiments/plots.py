"""Matplotlib figures of the experiments (PNG files; the Agg backend, no display needed).

Each figure has a builder ``*_figure(...)`` that returns the matplotlib
``Figure`` (tests inspect it) and a writer ``*_plot(..., path)`` that saves
it as PNG and returns the path.  Angles are in arcsec at the table, target
positions in deg, times in s (delays in ms).
"""
from __future__ import annotations

import math

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.colors  # noqa: E402
import matplotlib.patches  # noqa: E402
import matplotlib.patheffects  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

#: Unit sign of arcsec in figure texts.
ARCSEC = "\u2033"
#: Linear range [arcsec] of the matrix figure's symmetric-log axes.
MATRIX_LINTHRESH = 1.0
#: Colours of the two approach directions (ISO 230-2 up / down, lost motion from - / + side).
UP_COLOR, DOWN_COLOR = "tab:blue", "tab:red"
_BOX = {"boxstyle": "round,pad=0.4", "facecolor": "white", "edgecolor": "0.6", "alpha": 0.95}


def _save(fig: Figure, path: Path, dpi: int = 120) -> Path:
    """Write ``fig`` as PNG (everything outside the axes kept) and close it."""
    fig.savefig(path, dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return path


def _side_panel(ax, handles, labels, text: str, gid: str) -> None:
    """Legend (top) and a text box with id ``gid`` (bottom) to the right of ``ax``, clear of the data."""
    ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, borderaxespad=0.0)
    ax.text(1.02, 0.0, text, transform=ax.transAxes, ha="left", va="bottom", fontsize=8, family="monospace",
            bbox=_BOX, gid=gid)


# --- reversal --------------------------------------------------------------------------------------------


def reversal_peaks(result: dict) -> list[dict]:
    """Each reversal's spike as the metric found it (:func:`harness.metrics.tracking.reversal_metrics`).

    ``result`` is the output of :func:`harness.experiments.tracking.reversal`.
    Returns per reversal with a finite spike: ``t_reversal_s``, ``t_peak_s``
    [s], ``error_arcsec`` (signed error at the peak) and ``spike_arcsec``
    (the metric's value, which is what the figure writes).
    """
    peaks = []
    for tr, tp, e, spike in zip(result["reversal_times_s"], result["peak_times_s"], result["peak_errors_arcsec"],
                                result["spikes_arcsec"]):
        if spike is None or tp is None or not np.isfinite(spike):
            continue
        peaks.append({"t_reversal_s": float(tr), "t_peak_s": float(tp), "error_arcsec": float(e),
                      "spike_arcsec": float(spike)})
    return peaks


def _reversal_summary(result: dict) -> str:
    """One line with the run's spike, mean delay and RMS error (arcsec, ms)."""
    spike = result.get("reversal_spike_arcsec", float("nan"))
    delay = result.get("reversal_delay_s", float("nan"))
    rms = result.get("reversal_rms_arcsec", float("nan"))
    return (f"largest spike {spike:.2f}{ARCSEC}, mean delay {1e3 * delay:.0f} ms, RMS error {rms:.2f}{ARCSEC} "
            f"(band \u00b1{result.get('band_arcsec', float('nan')):g}{ARCSEC})")


def _mark_reversals(axes, times) -> None:
    """Vertical dotted lines at the reversal instants [s] on every panel."""
    for ax in axes:
        for n, tr in enumerate(times):
            ax.axvline(tr, color="0.45", ls=":", lw=1.0, label="reversal of the reference" if n == 0 else None)


def _annotate_peaks(ax, peaks: list[dict]) -> None:
    """Ring each spike and write its value [arcsec, with the sign of the error] and its time after the reversal [ms]."""
    for n, p in enumerate(peaks):
        up = p["error_arcsec"] >= 0
        ax.plot(p["t_peak_s"], p["error_arcsec"], "o", ms=6, mfc="none", mec="k",
                label="spike after a reversal:\nvalue, time after the reversal" if n == 0 else None)
        value = f"{'' if up else chr(0x2212)}{p['spike_arcsec']:.2f}{ARCSEC}"
        ax.annotate(f"{value}\n+{1e3 * (p['t_peak_s'] - p['t_reversal_s']):.0f} ms", (p["t_peak_s"], p["error_arcsec"]),
                    xytext=(5, 6 if up else -6), textcoords="offset points", ha="left", va="bottom" if up else "top",
                    fontsize=8, gid="reversal-peak", bbox={"boxstyle": "square,pad=0.1", "facecolor": "white",
                                                           "alpha": 0.8, "lw": 0})


def _mark_start(ax, t, err, times, band) -> None:
    """Name the start-up error before the first reversal, which no reversal metric window contains."""
    sel = t < (times[0] if len(times) else t[-1])
    if not sel.any() or np.max(np.abs(err[sel])) <= (band or 0.0):
        return
    k = int(np.argmax(np.abs(err[sel])))
    ax.annotate("start from rest\n(not a reversal)", (t[k], err[k]), xytext=(10, 0), textcoords="offset points",
                ha="left", va="center", fontsize=7, color="0.4", style="italic")


def reversal_figure(result: dict, time_s, reference_arcsec, table_arcsec, title: str = "") -> Figure:
    """Reference and table angle [arcsec] above the tracking error [arcsec], on a shared time axis [s].

    Reversal instants are dotted vertical lines; each reversal's spike (the
    metric's value, :func:`reversal_peaks`) is ringed and annotated with its
    value and its time after the reversal.  The error band of the metric is shaded.
    """
    t = np.asarray(time_s, dtype=float)
    ref, table = np.asarray(reference_arcsec, dtype=float), np.asarray(table_arcsec, dtype=float)
    err = ref - table
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6), sharex=True, gridspec_kw={"height_ratios": [1, 1.4]})
    top.plot(t, ref, "k--", lw=1.0, label="reference")
    top.plot(t, table, color="tab:blue", lw=1.0, label="table angle")
    top.set_ylabel("angle [arcsec]")
    band = result.get("band_arcsec")
    if band:
        bottom.axhspan(-band, band, color="tab:green", alpha=0.15, lw=0, label=f"\u00b1{band:g}{ARCSEC} band")
    bottom.plot(t, err, color="tab:red", lw=1.0, label="tracking error = reference \u2212 table angle")
    bottom.axhline(0.0, color="grey", lw=0.5)
    _mark_reversals((top, bottom), result["reversal_times_s"])
    _annotate_peaks(bottom, reversal_peaks(result))
    _mark_start(bottom, t, err, result["reversal_times_s"], band)
    bottom.margins(x=0.02, y=0.22)
    bottom.set_xlim(t[0], t[-1] + 0.09 * (t[-1] - t[0]))  # room for the last peak's label
    bottom.set_ylabel("tracking error [arcsec]")
    bottom.set_xlabel("time [s]")
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    top.set_title((title + "\n" if title else "") + _reversal_summary(result), fontsize=10)
    fig.tight_layout()
    return fig


def reversal_plot(result: dict, time_s, reference_arcsec, table_arcsec, path: Path, title: str = "") -> Path:
    """PNG of :func:`reversal_figure`."""
    return _save(reversal_figure(result, time_s, reference_arcsec, table_arcsec, title), path)


# --- ISO 230-2 -------------------------------------------------------------------------------------------


def iso230_text(result: dict) -> str:
    """The axis values of ISO 230-2 [arcsec] as the figure writes them."""
    u = ARCSEC
    lines = [f"A = {result['A']:.2f}{u}"]
    if "A_up" in result:
        lines[-1] += f"  (A\u2191 {result['A_up']:.2f}, A\u2193 {result['A_down']:.2f})"
    lines.append(f"B = {result['B']:.2f}{u}")
    if "B_mean" in result:
        lines[-1] += f"  (mean B_i {result['B_mean']:+.2f})"
    lines.append(f"R = {result['R']:.2f}{u}")
    if "R_up" in result:
        lines[-1] += f"  (R\u2191 {result['R_up']:.2f}, R\u2193 {result['R_down']:.2f})"
    for key in ("E", "M"):
        if key in result:
            lines.append(f"{key} = {result[key]:.2f}{u}")
    runs = result.get("runs")
    head = f"{len(result['targets_deg'])} targets" + (f", {runs} runs per direction" if runs else "")
    return head + "\n" + "\n".join(lines)


def _iso_direction(ax, t, dx, mean, s, runs, color: str, marker: str) -> list:
    """Mean deviation [arcsec] of one direction with its +-2s error bars and shaded band, and the single runs.

    Returns the legend handles: the mean with its bars, then the runs' markers if ``runs`` is given.
    """
    handles = [ax.errorbar(t + dx, mean, yerr=2 * s, fmt=marker + "-", color=color, ms=6, lw=1.2, capsize=4,
                           elinewidth=1.2)]
    ax.fill_between(t + dx, mean - 2 * s, mean + 2 * s, color=color, alpha=0.12, lw=0)
    if runs is not None:
        runs = np.asarray(runs, dtype=float)
        handles.append(ax.plot(np.repeat(t + dx, runs.shape[1]), runs.ravel(), ".", color=color, ms=3,
                               alpha=0.6)[0])
    return handles


def _target_ticks(ax, t) -> None:
    """Ticks at the targets [deg], 0.1 deg resolution, turned when neighbours are close."""
    close = len(t) > 1 and float(np.min(np.diff(t))) < 0.08 * max(float(np.ptp(t)), 1e-9)
    ax.set_xticks(t, [f"{v:.1f}".rstrip("0").rstrip(".") for v in t], fontsize=8, rotation=45 if close else 0)


def iso230_figure(result: dict, title: str = "") -> Figure:
    """ISO 230-2 report plot: x̄↑ and x̄↓ with their ±2s bars per target, x̄ bidirectional, A/B/R written.

    ``result``: :func:`harness.experiments.positioning.iso230_test` (arcsec,
    targets in deg).  The two directions are offset slightly along the target
    axis so that their bars do not hide each other; the legend and the axis
    values sit to the right of the axes.
    """
    t = np.asarray(result["targets_deg"], dtype=float)
    dx = 0.006 * max(float(np.ptp(t)), 1.0)
    fig, ax = plt.subplots(figsize=(10, 4.8))
    h_up = _iso_direction(ax, t, -dx, np.asarray(result["mean_up"]), np.asarray(result["s_up"]),
                          result.get("deviations_up_arcsec"), UP_COLOR, "^")
    h_dn = _iso_direction(ax, t, dx, np.asarray(result["mean_down"]), np.asarray(result["s_down"]),
                          result.get("deviations_down_arcsec"), DOWN_COLOR, "v")
    h_mean = ax.plot(t, result["mean"], "k--", lw=1, label="mean")[0]
    ax.axhline(0.0, color="grey", lw=0.5)
    _target_ticks(ax, t)
    ax.grid(True, alpha=0.3)
    ax.margins(y=0.1)
    ax.set_xlabel("target position [deg]")
    ax.set_ylabel("positioning deviation x = P \u2212 target [arcsec]")
    ax.set_title(title or "ISO 230-2 bidirectional positioning", fontsize=10)
    handles = [h_up[0], h_dn[0], h_mean] + h_up[1:] + h_dn[1:]
    labels = [r"$\bar{x}\!\uparrow \pm 2s\!\uparrow$  (approach in + direction)",
              r"$\bar{x}\!\downarrow \pm 2s\!\downarrow$  (approach in $-$ direction)",
              r"$\bar{x}$  bidirectional mean"]
    labels += ["single runs \u2191"] * len(h_up[1:]) + ["single runs \u2193"] * len(h_dn[1:])
    _side_panel(ax, handles, labels, iso230_text(result), "iso-metrics")
    fig.tight_layout()
    return fig


def iso230_plot(result: dict, path: Path, title: str = "") -> Path:
    """PNG of :func:`iso230_figure`."""
    return _save(iso230_figure(result, title), path)


# --- lost motion -----------------------------------------------------------------------------------------

#: How the figure states the sign convention (``lost_motion`` in :mod:`harness.experiments.positioning`).
LOST_MOTION_CONVENTION = ("lost motion = mean(from + side) \u2212 mean(from \u2212 side)\n"
                          "  (arrow: from the \u2212 side's mean to the + side's)\n"
                          "> 0: the table stops short of the target\n"
                          "     (it lags the motor, as with backlash)\n"
                          "< 0: the table stops past the target")


def lost_motion_figure(result: dict, title: str = "") -> Figure:
    """Offsets (table angle - target) [arcsec] after approaches from each side, per position, with the sign convention.

    Each approach is a marker (▼ from the + side, i.e. moving down; ▲ from the
    - side, moving up); the mean of each side is a bar, and the lost motion of
    each position is written between the two means.  The convention text box
    carries the experiment's value.
    """
    pos = list(result["positions_deg"])
    x = np.arange(len(pos), dtype=float)
    fig, ax = plt.subplots(figsize=(max(8.0, 2.2 * len(pos) + 5.0), 4.5))
    per_pos = result.get("lost_motion_per_position_arcsec", [None] * len(pos))
    sides = (("offsets_plus_side_arcsec", "from the + side (moving \u2212)", "v", DOWN_COLOR, 0.08),
             ("offsets_minus_side_arcsec", "from the \u2212 side (moving +)", "^", UP_COLOR, -0.08))
    handles, labels, means = [], [], {}
    for key, label, marker, color, dx in sides:
        for i, vals in enumerate(result[key]):
            h = ax.plot([x[i] + dx] * len(vals), vals, marker, color=color, ms=7, alpha=0.85)[0]
            ax.hlines(np.mean(vals), x[i] + dx - 0.12, x[i] + dx + 0.12, color=color, lw=2.0)
            means[(key, i)] = float(np.mean(vals))
        handles.append(h)
        labels.append(label)
    for i, lm in enumerate(per_pos):
        if lm is None:
            continue
        lo, hi = means[("offsets_minus_side_arcsec", i)], means[("offsets_plus_side_arcsec", i)]
        ax.annotate("", (x[i] + 0.3, hi), xytext=(x[i] + 0.3, lo),
                    arrowprops={"arrowstyle": "->", "color": "0.3", "lw": 1.0})
        ax.text(x[i] + 0.34, 0.5 * (lo + hi), f"{lm:+.2f}{ARCSEC}".replace("-", "\u2212"), va="center", fontsize=8,
                gid="lost-motion-value", bbox={"boxstyle": "square,pad=0.15", "facecolor": "white", "lw": 0})
    ax.axhline(0.0, color="grey", lw=0.5)
    ax.set_xticks(x, [f"{p:g}" for p in pos])
    ax.set_xlim(-0.6, len(pos) - 0.2)
    ax.margins(y=0.15)
    ax.grid(True, axis="y", alpha=0.3)
    ax.set_xlabel("target position [deg]")
    ax.set_ylabel("offset = table angle \u2212 target [arcsec]")
    ax.set_title(title or f"lost motion {result['lost_motion_arcsec']:+.3f}{ARCSEC}", fontsize=10)
    text = (LOST_MOTION_CONVENTION + f"\n\nmean over {len(pos)} position{'s' if len(pos) > 1 else ''}: "
            f"{result['lost_motion_arcsec']:+.3f}{ARCSEC}")
    handles.append(ax.plot([], [], color="k", lw=2.0)[0])
    labels.append("mean of each side")
    _side_panel(ax, handles, labels, text, "lost-motion-convention")
    fig.tight_layout()
    return fig


def lost_motion_plot(result: dict, path: Path, title: str = "") -> Path:
    """PNG of :func:`lost_motion_figure`."""
    return _save(lost_motion_figure(result, title), path)


# --- generic time history --------------------------------------------------------------------------------


def time_plot(record: np.ndarray, path: Path, names=("reference", "table.angle"), scale: float = 1.0,
              ylabel: str = "", title: str = "") -> Path:
    """Time histories [s] of ``names`` from a co-simulation record, times ``scale``; ``ylabel`` should give the unit."""
    fig, ax = plt.subplots(figsize=(8, 4))
    for name in names:
        ax.plot(record["time"], record[name] * scale, label=name, lw=1)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


# --- preload ---------------------------------------------------------------------------------------------


def preload_figure(result: dict) -> Figure:
    """Lost motion [arcsec] against assembly preload [N], the threshold and the analytic minimum preload marked.

    ``result``: :func:`harness.experiments.preload.preload_sweep`.  Preloads at
    which a mesh left its flank are crossed.
    """
    rows = result["rows"]
    f0 = np.array([r["preload_N"] for r in rows])
    lm = np.array([r["lost_motion_arcsec"] for r in rows])
    sep = np.array([bool(r["mesh_separated"]) for r in rows])
    fig, ax = plt.subplots(figsize=(9, 4.5))
    handles = [ax.plot(f0, lm, "o-", color="tab:blue")[0]]
    labels = ["lost motion (peak-to-peak\nbeyond the elastic part)"]
    if sep.any():
        handles.append(ax.plot(f0[sep], lm[sep], "x", color="tab:red", ms=11, mew=2)[0])
        labels.append("a mesh left its flank")
    handles.append(ax.axhline(result["threshold_arcsec"], color="grey", ls=":"))
    labels.append(f"threshold {result['threshold_arcsec']:g}{ARCSEC}")
    handles.append(ax.axvline(result["analytic_preload_N"], color="k", ls="--"))
    labels.append(f"analytic minimum preload\n{result['analytic_preload_N']:.0f} N")
    found = result.get("smallest_sufficient_preload_N")
    if found is not None:
        handles.append(ax.axvline(found, color="tab:green", lw=2, alpha=0.6))
        labels.append(f"smallest sufficient preload\nin the sweep: {found:g} N")
    ax.set_ylim(bottom=0.0)
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("preload assembly force [N]")
    ax.set_ylabel("lost motion [arcsec]")
    load = f"{result['steady_load_Nm']:g} \u00b1 {result['disturbance_Nm']:g} N\u00b7m"
    ax.set_title(f"Preload sufficiency: table load {load} at {result.get('frequency_Hz', float('nan')):g} Hz, "
                 "motors unpowered", fontsize=10)
    ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, borderaxespad=0.0)
    fig.tight_layout()
    return fig


def preload_plot(result: dict, path: Path) -> Path:
    """PNG of :func:`preload_figure`."""
    return _save(preload_figure(result), path)


# --- comparison matrix -----------------------------------------------------------------------------------

#: Panels of the matrix figure: row key, axis label, factor to the plotted unit, symmetric-log axis, value format.
MATRIX_PANELS = (("lost_motion_arcsec", "lost motion [arcsec]\n< 0: stops past the target", 1.0, True, "{:.2f}"),
                 ("reversal_spike_arcsec", "reversal spike [arcsec]", 1.0, True, "{:.1f}"),
                 ("reversal_rms_arcsec", "reversal RMS [arcsec]", 1.0, True, "{:.2f}"),
                 ("reversal_delay_s", "reversal delay [ms]", 1e3, False, "{:.0f}"),
                 ("iso_A_arcsec", "ISO 230-2 A [arcsec]", 1.0, True, "{:.2f}"),
                 ("iso_B_arcsec", "ISO 230-2 B [arcsec]", 1.0, True, "{:.2f}"),
                 ("iso_R_arcsec", "ISO 230-2 R [arcsec]", 1.0, True, "{:.2f}"))
#: Bar colours and legend names of the loops.
LOOP_COLORS = {"semi": "tab:blue", "full": "tab:orange"}
LOOP_NAMES = {"semi": "semi-closed (motor encoder)", "full": "fully closed (table encoder)"}


def _unique(seq) -> list:
    return list(dict.fromkeys(seq))


def _value_text(v: float, fmt: str) -> str:
    """A bar's value as written next to it: ``fmt``, more digits when that would show 0, a true minus sign."""
    text = fmt.format(v)
    if v != 0 and float(text) == 0:
        text = f"{v:.1g}"
    return text.replace("-", "\u2212")


def _plain_tick(v: float, _pos=None) -> str:
    """Tick label of a symmetric-log axis as a plain number (10, not 10^1)."""
    return f"{v:g}".replace("-", "\u2212")


def _symlog_ticks(lo: float, hi: float, most: int = 4) -> list[float]:
    """Decade ticks of a symmetric-log axis from ``lo`` to ``hi``: 0, +-1, +-10, ..., at most ``most`` per side.

    A wide axis (a jammed drive's 1e6 arcsec) takes every k-th decade, so labels never overlap.
    """
    ticks = [0.0]
    for sign, end in ((1.0, hi), (-1.0, -lo)):
        if end <= MATRIX_LINTHRESH:
            continue
        top = int(math.floor(math.log10(end / MATRIX_LINTHRESH)))
        stride = max(1, math.ceil((top + 1) / most))
        ticks += [sign * MATRIX_LINTHRESH * 10.0 ** e for e in range(0, top + 1, stride)]
    return sorted(ticks)


def _panel_limits(values, symlog: bool) -> tuple[float, float]:
    """Value-axis limits with zero inside and room for the value labels (1.5 decades on symmetric-log axes)."""
    v = np.asarray([x for x in values if np.isfinite(x)] or [0.0])
    lo, hi = min(0.0, float(v.min())), max(0.0, float(v.max()))
    if symlog:
        return (-30 * max(-lo, MATRIX_LINTHRESH) if lo < 0 else 0.0), 30 * max(hi, MATRIX_LINTHRESH)
    span = (hi - lo) or 1.0
    return lo - (0.4 * span if lo < 0 else 0.0), hi + 0.4 * span


def _matrix_panel(ax, rows, drives, loops, key, label, factor, symlog, fmt) -> None:
    """Horizontal bars of one metric: one row per drive, one bar per loop, the value written at its end."""
    from harness.experiments.matrix import cell_mark

    height = 0.8 / len(loops)
    values = []
    for r in rows:
        y = drives.index(r["drive"]) + (loops.index(r["loop"]) - (len(loops) - 1) / 2) * height
        mark = cell_mark(r, key)
        value = None if mark else r.get(key)
        if value is None or not np.isfinite(value):
            ax.text(0.0, y, f" {mark or chr(0x2014)}", va="center", fontsize=7, color="0.4",
                    gid=f"{r['drive']}/{r['loop']}/{mark or 'none'}")
            continue
        v = factor * float(value)
        values.append(v)
        ax.barh(y, v, height * 0.92, color=LOOP_COLORS.get(r["loop"], "0.5"), gid=f"{r['drive']}/{r['loop']}")
        ax.text(v, y, f" {_value_text(v, fmt)} ", va="center", ha="left" if v >= 0 else "right", fontsize=7)
    limits = _panel_limits(values, symlog)
    if symlog:
        ax.set_xscale("symlog", linthresh=MATRIX_LINTHRESH, linscale=0.6)
        ax.xaxis.set_major_locator(matplotlib.ticker.FixedLocator(_symlog_ticks(*limits)))
        ax.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(_plain_tick))
    ax.set_xlim(*limits)
    ax.axvline(0.0, color="k", lw=0.8)
    ax.grid(True, axis="x", which="major", alpha=0.3)
    ax.set_xlabel(label, fontsize=9)
    ax.tick_params(axis="x", labelsize=7)


def matrix_figure(rows: list[dict], title: str = "") -> Figure:
    """Comparison matrix: one panel per metric, one row per drive, one bar per loop; signs kept.

    Angles [arcsec] are on symmetric-log axes (linear within
    +-:data:`MATRIX_LINTHRESH`, logarithmic beyond), so a negative lost motion
    is a bar left of zero; the delay is linear in ms.  Every bar has its value
    written at its end; a figure that is not a measurement reads 'jammed',
    'diverged' or 'failed' in place of its bar (:func:`harness.experiments.matrix.cell_mark`),
    and a note under the figure says what the mark means.  ISO 230-2 panels
    appear when the rows have them.  The figure grows with the number of drives.
    """
    from harness.experiments.matrix import MARK_NOTES, cell_mark

    drives, loops = _unique(r["drive"] for r in rows), _unique(r["loop"] for r in rows)
    panels = [p for p in MATRIX_PANELS if any(p[0] in r for r in rows) or not p[0].startswith("iso_")]
    marks = _unique(m for r in rows for p in panels if (m := cell_mark(r, p[0])) in MARK_NOTES)
    height = 0.17 * len(rows) + 0.25 * len(drives) + 1.8
    widths = [1.6 if any((r.get(p[0]) or 0) < 0 for r in rows) else 1.0 for p in panels]  # both sides of zero
    fig, axes = plt.subplots(1, len(panels), figsize=(2.1 * sum(widths) + 1.4, height), sharey=True, squeeze=False,
                             layout="constrained", gridspec_kw={"width_ratios": widths})
    for ax, panel in zip(axes[0], panels):
        _matrix_panel(ax, rows, drives, loops, *panel)
        for y in np.arange(len(drives) - 1) + 0.5:
            ax.axhline(y, color="0.85", lw=0.6)
    axes[0][0].set_yticks(np.arange(len(drives)), drives, fontsize=8)
    axes[0][0].set_ylim(len(drives) - 0.5, -0.5)
    handles = [plt.Rectangle((0, 0), 1, 1, color=LOOP_COLORS.get(lp, "0.5")) for lp in loops]
    fig.legend(handles, [LOOP_NAMES.get(lp, lp) for lp in loops], loc="outside lower center", ncol=len(loops),
               fontsize=8, frameon=False)
    if marks:
        fig.text(0.5, 0.0, "\n".join(f"{m}: {MARK_NOTES[m]}" for m in marks), ha="center", va="top", fontsize=7,
                 wrap=True, gid="marks")
    fig.suptitle((title or "Comparison matrix") + "\nangles at the table; arcsec axes symmetric-log "
                 f"(linear within \u00b1{MATRIX_LINTHRESH:g}{ARCSEC}, logarithmic beyond), signs kept", fontsize=10)
    return fig


def matrix_plot(rows: list[dict], path: Path, title: str = "") -> Path:
    """PNG of :func:`matrix_figure`."""
    return _save(matrix_figure(rows, title), path, dpi=110)


# --- limit-cycle map -------------------------------------------------------------------------------------

#: Units of the controller gains (table-referred; harness.servo.controllers).
GAIN_UNITS = {"kp": "N\u00b7m/rad", "ki": "N\u00b7m/(rad\u00b7s)", "kd": "N\u00b7m\u00b7s/rad",
              "kv": "1/s", "kp_v": "N\u00b7m\u00b7s/rad", "ki_v": "N\u00b7m/rad"}
_OUTLINE = [matplotlib.patheffects.withStroke(linewidth=2.5, foreground="w")]


def _map_grid(r: dict, metric: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Metric, linear stability and limit-cycle flag on the (Ki scale, Kp scale) grid of one map (kp-major rows)."""
    sp, si = r["kp_scales"], r["ki_scales"]
    z = np.full((len(si), len(sp)), np.nan)
    stable = np.zeros_like(z, dtype=bool)
    cyc = np.zeros_like(z, dtype=bool)
    for n, (_, row) in enumerate(r["table"].iterrows()):
        i, j = n % len(si), n // len(si)
        z[i, j] = float(row[metric]) if row["status"] == "ok" else np.nan
        stable[i, j] = bool(row["lin.stable"])
        cyc[i, j] = bool(row["limit_cycle"])
    return z, stable, cyc


def map_marks(r: dict) -> dict:
    """``{(i, j): "diverged" | "failed"}``: the map's cells that are not measurements (grid as :func:`_map_grid`)."""
    from harness.experiments.matrix import DIVERGED, diverged_status

    n_ki = len(r["ki_scales"])
    return {(n % n_ki, n // n_ki): DIVERGED if diverged_status(row["status"]) else "failed"
            for n, (_, row) in enumerate(r["table"].iterrows()) if row["status"] != "ok"}


def _stability_boundary(ax, stable: np.ndarray) -> None:
    """Cyan cell edges between linearly stable and unstable grid cells."""
    ni, nj = stable.shape
    for i in range(ni):
        for j in range(nj):
            if j + 1 < nj and stable[i, j] != stable[i, j + 1]:
                ax.plot([j + 1, j + 1], [i, i + 1], color="c", lw=2.0)
            if i + 1 < ni and stable[i, j] != stable[i + 1, j]:
                ax.plot([j, j + 1], [i + 1, i + 1], color="c", lw=2.0)


def _gain_label(name: str, design_value: float) -> str:
    """Axis label of a gain scale: the scale is dimensionless, the design gain carries its unit."""
    return f"{name} scale [\u2013]\n(design {name} = {design_value:.4g} {GAIN_UNITS.get(name, '')})"


def _map_panel(fig, ax, r: dict, metric: str, norm) -> None:
    """One drive's map: amplitude colours, unstable cells hatched, limit cycles crossed, the design ringed."""
    z, stable, cyc = _map_grid(r, metric)
    sp, si = r["kp_scales"], r["ki_scales"]
    pc = ax.pcolormesh(np.arange(len(sp) + 1), np.arange(len(si) + 1), np.clip(z, norm.vmin, None), cmap="magma",
                       norm=norm, shading="flat")
    for i, j in zip(*np.nonzero(~stable)):
        ax.add_patch(matplotlib.patches.Rectangle((j, i), 1, 1, fill=False, hatch="///", edgecolor="0.5", lw=0))
    _stability_boundary(ax, stable)
    for i, j in zip(*np.nonzero(cyc)):
        ax.text(j + 0.5, i + 0.5, "\u00d7", ha="center", va="center", color="k", fontsize=16, path_effects=_OUTLINE)
    for (i, j), mark in map_marks(r).items():  # blank in the colours: say why
        ax.text(j + 0.5, i + 0.5, mark, ha="center", va="center", color="k", fontsize=7, path_effects=_OUTLINE,
                gid=f"mark/{mark}")
    if 1.0 in sp and 1.0 in si:
        ax.plot(sp.index(1.0) + 0.5, si.index(1.0) + 0.5, "o", mfc="none", mec="c", mew=2, ms=16)
    d = r["design"]
    ax.set_xticks(np.arange(len(sp)) + 0.5, [f"{s:g}" for s in sp])
    ax.set_yticks(np.arange(len(si)) + 0.5, [f"{s:g}" for s in si])
    ax.set_xlabel(_gain_label(r["kp"], d["gains"][r["kp"]]), fontsize=9)
    ax.set_ylabel(_gain_label(r["ki"], d["gains"][r["ki"]]), fontsize=9)
    s = r["summary"]
    bw = s["max_bandwidth_without_limit_cycle_rad_s"]
    bw_text = "none" if not np.isfinite(bw) else f"{bw:.0f} rad/s"
    ax.set_title(f"{d['drive']} ({d['loop']}, {d['controller']}): {s['limit_cycles']} of {s['points']} points "
                 f"hunt\nlargest linear bandwidth without a limit cycle: {bw_text}", fontsize=9)
    fig.colorbar(pc, ax=ax, label="rest amplitude [arcsec] (log scale)")


def limit_cycle_figure(results: list[dict], metric: str = "m.rest_amplitude_arcsec") -> Figure:
    """Heatmap of a rest-experiment metric [arcsec] over the (Kp, Ki) scales per drive, with the linear stability.

    ``results``: :func:`harness.campaigns.tuning.limit_cycle_map` outputs.  Cells the
    linear model calls unstable are hatched and bounded by a cyan line; cells
    with a detected limit cycle (column ``limit_cycle``) carry a cross; the
    linear design (scales 1, 1) is ringed; a cell that is not a measurement
    reads 'diverged' or 'failed' (:func:`map_marks`), with a legend note.  Amplitudes below 1e-3 arcsec take the lowest colour.
    """
    from harness.experiments.matrix import DIVERGED, MARK_NOTES

    vmax = max(float(np.nanmax(np.abs(r["table"][metric].astype(float)))) for r in results)
    norm = matplotlib.colors.LogNorm(vmin=1e-3, vmax=max(vmax, 1e-2) if np.isfinite(vmax) else 1.0)
    fig, axes = plt.subplots(1, len(results), figsize=(5.6 * len(results), 4.8), squeeze=False, layout="constrained")
    for ax, r in zip(axes[0], results):
        _map_panel(fig, ax, r, metric, norm)
    thr = results[0]["summary"]["threshold_arcsec"]
    handles = [plt.Line2D([], [], ls="", marker="x", color="k", ms=8, mew=2),
               matplotlib.patches.Patch(facecolor="w", edgecolor="0.3", hatch="///"),
               plt.Line2D([], [], color="c", lw=2),
               plt.Line2D([], [], ls="", marker="o", mfc="none", mec="c", mew=2, ms=10)]
    labels = [f"limit cycle in co-simulation (> {thr:g}{ARCSEC})", "linear model unstable",
              "linear stability boundary", "linear design"]
    if any(DIVERGED in map_marks(r).values() for r in results):
        handles.append(plt.Line2D([], [], ls=""))
        labels.append(f"{DIVERGED}: {MARK_NOTES[DIVERGED]}")
    fig.legend(handles, labels, loc="outside lower center", ncol=2, fontsize=8, frameon=False)
    return fig


def limit_cycle_heatmap(results: list[dict], path: Path, metric: str = "m.rest_amplitude_arcsec") -> Path:
    """PNG of :func:`limit_cycle_figure`."""
    return _save(limit_cycle_figure(results, metric), path)
