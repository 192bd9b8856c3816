"""Sweep tables on disk: the streamed jsonl, CSV and Parquet, and their comparison."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from harness.experiments.matrix import DIVERGED, MARK_NOTES, diverged_status
from harness.experiments.registry import COST_TERMS

#: Columns that differ between runs of the same case (wall times, worker identity).
RUNTIME_COLUMNS = ("runtime_s", "dostep_s", "worker")




def save_table(table, out: Path) -> list[Path]:
    """``sweep.csv`` and, when pyarrow is importable, ``sweep.parquet``."""
    paths = [out / "sweep.csv"]
    table.to_csv(paths[0], index=False)
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        return paths
    paths.append(out / "sweep.parquet")
    table.to_parquet(paths[1], index=False)
    return paths


def json_default(v):
    if isinstance(v, (np.floating, np.integer, np.bool_)):
        return v.item()
    return str(v)


def same_table(a, b) -> bool:
    """True if two sweep tables agree exactly in every column except :data:`RUNTIME_COLUMNS`."""
    cols = [c for c in a.columns if c not in RUNTIME_COLUMNS]
    if sorted(cols) != sorted(c for c in b.columns if c not in RUNTIME_COLUMNS):
        return False
    return a[cols].reset_index(drop=True).equals(b[cols].reset_index(drop=True))


def read_rows(path: Path) -> list[dict]:
    """Rows already streamed to a ``sweep.jsonl`` (a torn last line from a killed sweep is ignored)."""
    rows = []
    if path.is_file():
        for line in path.read_text().splitlines():
            try:
                rows.append(json.loads(line))
            except json.JSONDecodeError:
                continue
    return rows


# --------------------------------------------------------------------------- tuning report tables
def tuning_header() -> list[str]:
    """Header lines of the Markdown tuning table (one row per tuned drive)."""
    return ["| drive | linear Kp, Ki | linear PM / GM / bandwidth | co-sim runs | best Kp, Ki (margins kept) | "
            f"cost at design | best cost | best {' / '.join(t.label for t in COST_TERMS)} | best PM / GM / bandwidth |",
            "|---|---|---|---|---|---|---|---|---|"]


def tuning_rows(drive: str, r: dict) -> list[str]:
    """Markdown rows of one drive's refinement result (``refine_grid`` / ``refine_optimize``)."""
    d, best, at = r["design"], r["best"], r["at_design"]
    kp, ki = ("kv", "ki_v") if d["controller"] == "cascade" else ("kp", "ki")
    lin = d["linear"]
    if best is None:
        return []
    lines = [
        f"| {drive} | {d['gains'][kp]:.4g}, {d['gains'][ki]:.4g} | {lin['pm_deg']:.0f} deg / "
        f"{lin['gm_dB']:.1f} dB / {lin['bandwidth_rad_s']:.0f} rad/s | {r['runs']} | "
        f"{best[f'gain.{kp}']:.4g}, {best[f'gain.{ki}']:.4g} | "
        f"{at['m.cost'] if at and at['status'] == 'ok' else float('nan'):.1f} | {best['m.cost']:.1f} | "
        f"{_cost_terms(best)} | "
        f"{best['lin.pm_deg']:.0f} deg / {best['lin.gm_dB']:.1f} dB / {best['lin.bandwidth_rad_s']:.0f} rad/s |"]
    free = r.get("best_ignoring_margins")
    if free is not None and free["case"] != best["case"]:
        lines.append(f"| {drive}, margins ignored | | | | {free[f'gain.{kp}']:.4g}, {free[f'gain.{ki}']:.4g} | "
                     f"| {free['m.cost']:.1f} | {_cost_terms(free)} | {free['lin.pm_deg']:.0f} deg / "
                     f"{free['lin.gm_dB']:.1f} dB / {free['lin.bandwidth_rad_s']:.0f} rad/s |")
    if r.get("rejected_by_margins"):
        lines.append(f"| {drive}: {r['rejected_by_margins']} candidates rejected by the linear margins "
                     f"without a co-simulation | | | | | | | | |")
    return lines


def _cost_terms(row: dict) -> str:
    """The metrics a sweep row's cost weighs (:data:`harness.experiments.registry.COST_TERMS`), ``A / spike / ...``."""
    return " / ".join(f"{row[f'm.{t.metric}']:.{t.digits}f}" for t in COST_TERMS)


def limit_cycle_rows(maps: list[dict]) -> list[str]:
    """Markdown table of the limit-cycle maps (``limit_cycle_map`` results)."""
    def bw(v):
        return "none" if v != v else f"{v:.0f} rad/s"

    lines = ["| drive | grid points | linearly stable | limit cycles (in stable region) | smallest rest "
             "amplitude, stable region | max bandwidth, stable | max bandwidth, stable, no limit cycle | "
             "max bandwidth, margins met, no limit cycle |", "|---|---|---|---|---|---|---|---|"]
    for m in maps:
        s = m["summary"]
        lines.append(f"| {m['design']['drive']} | {s['points']} | {s['linearly_stable']} | {s['limit_cycles']} "
                     f"({s['limit_cycles_in_stable_region']}) | {s['min_amplitude_stable_arcsec']:.3g} arcsec | "
                     f"{bw(s['max_bandwidth_stable_rad_s'])} | {bw(s['max_bandwidth_without_limit_cycle_rad_s'])} | "
                     f"{bw(s['max_bandwidth_with_margins_without_limit_cycle_rad_s'])} |")
    notes = [f"{m['design']['drive']}: {n} point(s)" for m in maps if (n := _diverged_points(m))]
    if notes:
        lines += ["", f"diverged ({'; '.join(notes)}): {MARK_NOTES[DIVERGED]}. Those points are not "
                      "measurements; the map leaves them blank and marks them."]
    return lines


def _diverged_points(m: dict) -> int:
    """Points of a limit-cycle map whose FMU refused a step with its divergence guard."""
    table = m.get("table")
    return 0 if table is None else int(sum(diverged_status(s) for s in table["status"]))
