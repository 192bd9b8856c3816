"""The ``paper`` job: run :mod:`harness.paper.study`, draw every figure, write ``paper.json`` and ``paper.md``.

``run(out, scope=FULL)`` regenerates everything docs/paper-reproduction.md
shows; ``REDUCED`` is the same job on coarser grids (the test runs it).
"""
from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from harness.strict_json import strict
from harness.paper import plots as paper_plots
from harness.paper import study as ps


@dataclass(frozen=True)
class PaperScope:
    """Grid sizes of the job."""

    tau_end: float = 600.0
    floquet_Omegas: int = 240
    floquet_kas: int = 81
    floquet_steps: int = 1500
    light_Omegas: int = 66
    strong_Omegas: int = 86
    lyap_Omegas: int = 35
    settle: int = 80
    sample: int = 48
    lyap_periods: int = 200
    rattle_periods: int = 250
    section_settle: int = 200
    section_sample: int = 400
    classify: bool = True


FULL = PaperScope()
REDUCED = PaperScope(tau_end=400.0, floquet_Omegas=24, floquet_kas=9, floquet_steps=600, light_Omegas=6, strong_Omegas=6,
                lyap_Omegas=3, settle=30, sample=16, lyap_periods=60, rattle_periods=60, section_settle=60,
                section_sample=64, classify=False)


def run(out: Path, scope: PaperScope = FULL, log=print) -> dict:
    """Run the whole study into ``out``; returns the JSON-able summary (also written to paper.json)."""
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    figs = {}
    t1 = ps.table1()
    d = t1["derived"]
    base = ps.paper_oscillator(d)
    log("Table 1 and eq. (10) ...")
    sol = ps.solve(base, scope.tau_end)
    conv = ps.convergence(base)
    figs["fig4"] = paper_plots.fig4(sol, out / "fig4.png")
    ste = ps.ste_forms(d)
    fig4_metrics = ps.response_metrics(base, scope.tau_end)

    log("Tables 3 and 4, Figs. 5 and 6 ...")
    t3 = ps.table3(base, scope.tau_end, classify_cases=scope.classify)
    t4 = ps.table4(base, scope.tau_end, classify_cases=scope.classify)
    runs5 = [(f"zeta = {r['zeta']}", r) for r in t3]  # the rows carry their time histories
    runs6 = [(f"k_a = {r['k_a']}", r) for r in t4]
    figs["fig5"] = paper_plots.family(runs5, out / "fig5.png", "Fig. 5 regenerated: mesh damping ratio")
    figs["fig6"] = paper_plots.family(runs6, out / "fig6.png", "Fig. 6 regenerated: stiffness fluctuation ratio")

    log("Floquet stability chart ...")
    fl = ps.floquet_study(base, np.geomspace(0.02, 4.0, scope.floquet_Omegas), np.linspace(0, 1, scope.floquet_kas),
                          scope.floquet_steps)
    figs["floquet"] = paper_plots.floquet_chart(fl, out / "floquet.png")

    log("gear rattle vs preloaded: sweeps, bifurcation diagrams, Lyapunov exponents ...")
    rat = ps.rattle_study(np.linspace(0.3, 1.6, scope.light_Omegas), np.linspace(0.3, 2.0, scope.strong_Omegas),
                          np.linspace(0.3, 2.0, scope.lyap_Omegas), settle=scope.settle, sample=scope.sample,
                          lyap_periods=scope.lyap_periods)
    for name, title in (("light", "Kahraman-Singh gear pair, light STE (Kahraman & Singh 1990 parameter set)"),
                        ("strong", "Clearance oscillator, strong STE e1 = 0.5 (Kahraman & Singh form)")):
        figs[f"bifurcation_{name}"] = paper_plots.bifurcation_diagram(rat[name], out / f"bifurcation_{name}.png", title)
        figs[f"response_{name}"] = paper_plots.frequency_response(rat[name], out / f"response_{name}.png", title)
    figs["lyapunov"] = paper_plots.lyapunov_plot(rat["lyapunov"], out / "lyapunov.png")
    n_set, n_smp = scope.section_settle, scope.section_sample
    sections = {"conventional, Omega = 1": ps.section_and_spectrum(ps.RATTLE_STRONG, n_set, n_smp),
                "preloaded, Omega = 1": ps.section_and_spectrum(ps.RATTLE_STRONG.with_(f0=ps.RATTLE_STRONG.f0 + ps.PRELOAD_F),
                                                                n_set, n_smp),
                "paper point, k_a = 0.4": ps.section_and_spectrum(ps.with_ka(base, 0.4), 30, 64)}
    figs["sections"] = paper_plots.section_plot(sections, out / "sections.png", "Steady states: Poincare, FFT, Lyapunov")

    log("dimensional model ...")
    dim = ps.dimensional_study(rattle_periods=scope.rattle_periods)
    figs["dimensional"] = paper_plots.dimensional_plot(dim, out / "dimensional.png")

    summary = {
        "table1": t1["rows"],
        "eq10": {"h": sol["h"], "tau_end": float(sol["tau"][-1]), "rk4_error": sol["error"], "convergence": conv,
                 "transient_duration": fig4_metrics["transient_duration"], "ss_amplitude": fig4_metrics["ss_amplitude"],
                 "ss_mean": fig4_metrics["ss_mean"]},
        "ste": ste,
        "table3": [_strip(r) for r in t3], "table4": [_strip(r) for r in t4],
        "floquet": {"points": fl["points"], "lowest_unstable_Omega": fl["lowest_unstable_Omega"],
                    "liouville_error": fl["chart"]["liouville_error"]},
        "rattle": {name: {kind: {"hysteresis": rat[name][kind]["hysteresis"],
                                 "up": [_row(r) for r in rat[name][kind]["up"]],
                                 "down": [_row(r) for r in rat[name][kind]["down"]]}
                          for kind in ("conventional", "preloaded")} for name in ("light", "strong")},
        "lyapunov": rat["lyapunov"],
        "sections": {k: v["classification"] for k, v in sections.items()},
        "dimensional": {"paper_error": dim["paper"]["error"],
                        **{k: {kk: vv for kk, vv in dim[k].items() if kk not in ("tau", "x")}
                           for k in ("conventional", "preloaded")}},
        "figures": {k: str(Path(v).name) for k, v in figs.items()},
        "runtime_s": time.perf_counter() - t0,
    }
    summary["units"] = PAPER_UNITS
    (out / "paper.json").write_text(json.dumps(strict(summary), indent=1, default=_json, allow_nan=False))
    (out / "paper.md").write_text(format_tables(summary))
    return summary


#: Units of paper.json.  Eq. (10) is dimensionless (x in units of the length l, tau = omega_0 t), so
#: every number is "1" (``"default"``) except the dimensional FMU runs' inputs and the run time.
PAPER_UNITS = {"default": "1", "runtime_s": "s",
               **{f"dimensional.{case}.{key}": unit for case in ("conventional", "preloaded")
                  for key, unit in (("torque", "N.m"), ("speed", "rad/s"), ("mean_force", "N"))}}


def _strip(row: dict) -> dict:
    return {k: v for k, v in row.items() if k not in ("tau", "x", "x_ss")}


def _row(r: dict) -> dict:
    return {k: r[k] for k in ("Omega", "amplitude", "period", "impacts", "x_min", "x_max")}


def _json(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, complex):
        return [v.real, v.imag]
    return str(v)


def format_tables(s: dict) -> str:
    """Markdown: Table 1, the RK4 check, Tables 3 and 4 with verdicts, the classifications."""
    L = ["## Table 1: derived vs paper", "", "| symbol | derived | rounded | paper | match |", "|---|---|---|---|---|"]
    for r in s["table1"]:
        L.append(f"| {r['symbol']} | {r['derived']:.6g} | {r['rounded']} | {r['paper']} | {'yes' if r['match'] else 'no'} |")
    e = s["eq10"]
    L += ["", f"Eq. (10) by RK4 at h = {e['h']:g} over tau in [0, {e['tau_end']:.0f}]: max |x - x_ref| / max |x_ref| = "
          f"{e['rk4_error']:.2e} against DOP853 (rtol 1e-11).", "",
          "| h | RK4 error |", "|---|---|"]
    L += [f"| {c['h']:g} | {c['error']:.2e} |" for c in e["convergence"]]
    L += ["", f"Fig. 4 point: transient ends (1 % band) at tau = {e['transient_duration']:.0f} (paper: about 100); "
          f"steady state x = {e['ss_mean']:.1f} +- {e['ss_amplitude']:.1f}."]
    L += ["", "## Table 3: mesh damping ratio", "",
          "| zeta | paper transient | transient tau_t | zeta tau_t | paper amplitude | A_ss | A_dyn | verdict | evidence |",
          "|---|---|---|---|---|---|---|---|---|"]
    for r in s["table3"]:
        L.append(f"| {r['zeta']} | ~{r['paper_transient']} | {r['transient_duration']:.0f} | {r['zeta_tau']:.2f} | "
                 f"{r['paper_amplitude']} | {r['ss_amplitude']:.2f} | {r['ss_dynamic']:.3f} | {r['verdict']} | {r['evidence']} |")
    L += ["", "## Table 4: stiffness fluctuation ratio", "",
          "| k_a | paper transient | transient amplitude | paper steady state | A_ss | A_ss / mean | classification | verdict | evidence |",
          "|---|---|---|---|---|---|---|---|---|"]
    for r in s["table4"]:
        L.append(f"| {r['k_a']} | {r['paper_transient']} | {r['transient_amplitude']:.0f} | {r['paper_steady']} | "
                 f"{r['ss_amplitude']:.1f} | {100 * r['relative_amplitude']:.1f} % | {r['classification']['label']} | "
                 f"{r['verdict']} | {r['evidence']} |")
    if any("classification" in r and "lyapunov" in r["classification"] for r in s["table3"]):
        L += ["", "## Steady-state classification of every Table 3-4 case", "",
              "| case | label | Lyapunov [1/tau] | Floquet exponent | Poincare period | power at n Omega |", "|---|---|---|---|---|---|"]
        for tab, key in (("table3", "zeta"), ("table4", "k_a")):
            for r in s[tab]:
                c = r["classification"]
                L.append(f"| {key} = {r[key]} | {c['label']} | {c['lyapunov']:+.4f} | {c['floquet_exponent']:+.4f} | "
                         f"{c.get('poincare_period')} | {100 * c.get('harmonic_fraction', float('nan')):.2f} % |")
    L += ["", "## Operating points: Poincare / FFT / Lyapunov", "", "| point | label | Lyapunov | impacts | power at n Omega |",
          "|---|---|---|---|---|"]
    for k, c in s["sections"].items():
        L.append(f"| {k} | {c['label']} | {c['lyapunov']:+.4f} | {c['impacts']} | {100 * c['harmonic_fraction']:.1f} % |")
    dm = s["dimensional"]
    L += ["", "## Dimensional model", "", f"Paper point: DriveModel vs eq. (10): {dm['paper_error']:.1e} of max |x|.", "",
          "| case | torque N.m | speed r/min | mean mesh force N | impacts | Poincare period | Lyapunov (model) | Lyapunov (eq.) | label (eq.) |",
          "|---|---|---|---|---|---|---|---|---|"]
    for k in ("conventional", "preloaded"):
        q = dm[k]
        L.append(f"| {k} | {q['torque']:.3g} | {q['speed'] * 60 / (2 * np.pi):.0f} | {q['mean_force']:.0f} | {q['impacts']} | "
                 f"{q['period']} | {q['lyapunov']:+.4f} | {q['reference']['lyapunov']:+.4f} | {q['reference']['label']} |")
    return "\n".join(L) + "\n"
