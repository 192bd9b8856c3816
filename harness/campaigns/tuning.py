"""Controller tuning: python-control design on the linear model first, then co-simulation refinement.

* :func:`linear_design`: the margin-constrained, largest-bandwidth design of
  :mod:`harness.servo.design` for a drive and loop (PM >= 45 deg, GM >= 6 dB).
* :func:`refine_grid` / :func:`refine_optimize`: scale the designed gains
  and score each candidate by co-simulation with the ``tuning`` experiment
  of :mod:`harness.campaigns`, cost J = A + 0.5 spike + 100 s^-1 settling
  (arcsec; abridged ISO 230-2 cycle, sine reversal, step).  The best
  candidate must still meet the design margins on the linear model.  The
  grid runs on any sweep backend; the optimiser is scipy's Nelder-Mead on
  log2 gain scales (candidates that miss the margins are rejected without a
  co-simulation).
* :func:`limit_cycle_map`: the ``rest`` experiment over a (Kp, Ki) grid,
  with the linear model's stability, margins and bandwidth at every point,
  to show where backlash, not the linear dynamics, limits the gains.

Gains: PID ``kp`` [N.m/rad], ``ki`` [N.m/(rad.s)]; cascade ``kv`` [1/s]
(position loop) and ``ki_v`` [N.m/rad] (velocity-loop integral), the Kp and
Ki of the cascade.
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Callable

import numpy as np

from harness.servo.controllers import CascadeGains, PIDGains
from harness.servo.defaults import BASELINE_CONTROLLER, GM_MIN, PM_MIN
from harness.servo.design import cascade_margins, margins, two_mass_model
from harness.cosim.backends import LocalBackend
from harness.campaigns.cases import Case, build_config
from harness.campaigns.cost import cost_weights  # noqa: F401 - re-exported for reports
from harness.campaigns.runner import run_sweep
from harness.campaigns.tables import save_table

#: Gain names that play Kp and Ki, per controller.
KP_KI = {"pid": ("kp", "ki"), "cascade": ("kv", "ki_v")}


def linear_metrics(params: dict, loop: str, gains, step: float, model=None) -> dict:
    """Stability, margins and closed-loop bandwidth of ``gains`` on the two-mass model of ``params``.

    For the cascade the position loop's values are reported (the velocity
    loop's PM/GM are added with a ``v_`` prefix).  ``model``: the
    :class:`harness.servo.design.TwoMass` of ``params`` if the caller has it.
    """
    model = model or two_mass_model(params)
    if isinstance(gains, CascadeGains):
        inner, outer = cascade_margins(model, gains, step, loop)
        return {"stable": bool(outer["stable"]), "pm_deg": outer["phase_margin_deg"], "gm_dB": outer["gain_margin_dB"],
                "bandwidth_rad_s": outer["bandwidth_rad_s"], "v_pm_deg": inner["phase_margin_deg"],
                "v_gm_dB": inner["gain_margin_dB"]}
    m = margins(model, gains, step, loop)
    return {"stable": bool(m["stable"]), "pm_deg": m["phase_margin_deg"], "gm_dB": m["gain_margin_dB"],
            "bandwidth_rad_s": m["bandwidth_rad_s"]}


def linear_design(drive: str, loop: str = "semi", controller: str | None = None, params: dict | None = None,
                  step: float = 1e-3) -> dict:
    """The python-control design for a drive: gains, margins and bandwidth on the linear model."""
    case = Case(drive=drive, loop=loop, controller=controller or BASELINE_CONTROLLER[loop], params=params or {}, step=step)
    config = build_config(case)
    gains = config.cascade if config.cascade is not None else config.gains
    return {"drive": drive, "loop": loop, "controller": case.controller, "gains": dataclasses.asdict(gains),
            "linear": linear_metrics(config.plant, loop, gains, step), "plant": config.plant}


def _gain_obj(design: dict, gains: dict):
    cls = CascadeGains if design["controller"] == "cascade" else PIDGains
    return cls(**{**design["gains"], **gains})


def _with_linear(table, design: dict, step: float):
    kp, ki = KP_KI[design["controller"]]
    model = two_mass_model(design["plant"])  # one model for every row
    lin = [linear_metrics(design["plant"], design["loop"], _gain_obj(design, {kp: r[f"gain.{kp}"], ki: r[f"gain.{ki}"]}),
                          step, model) for _, r in table.iterrows()]
    for key in ("stable", "pm_deg", "gm_dB", "bandwidth_rad_s"):
        table[f"lin.{key}"] = [m[key] for m in lin]
    return table


def tuning_cases(design: dict, kp_scales, ki_scales, params: dict | None = None, options: dict | None = None,
                 step: float = 1e-3) -> list[Case]:
    """``tuning`` cases on the grid Kp = s_p Kp0, Ki = s_i Ki0 around the linear design."""
    kp, ki = KP_KI[design["controller"]]
    g = design["gains"]
    return [Case(drive=design["drive"], loop=design["loop"], experiment="tuning", controller=design["controller"],
                 gains={kp: g[kp] * a, ki: g[ki] * b}, params=params or {}, options=options or {}, step=step)
            for a in kp_scales for b in ki_scales]


def refine_grid(drive: str, loop: str, fmu, kp_scales=(0.5, 1.0, 2.0), ki_scales=(0.5, 1.0, 2.0),
                backend=None, controller: str | None = None, params: dict | None = None, options: dict | None = None,
                out=None, resume: bool = False, progress: Callable | None = None, step: float = 1e-3) -> dict:
    """Linear design, then a co-simulated grid of scaled gains; the best is the lowest cost."""
    design = linear_design(drive, loop, controller, params, step)
    cases = tuning_cases(design, kp_scales, ki_scales, params, options, step)
    table = run_sweep(cases, fmu, backend or LocalBackend(1), out=out, resume=resume, progress=progress)
    table = _with_linear(table, design, step)
    table["meets_margins"] = [_meets(r) for _, r in table.iterrows()]
    if out is not None:
        save_table(table, Path(out))
    ok = table[table["status"] == "ok"]
    admissible = ok[ok["meets_margins"]]
    best = admissible.loc[admissible["m.cost"].idxmin()].to_dict() if len(admissible) else None
    free = ok.loc[ok["m.cost"].idxmin()].to_dict() if len(ok) else None
    design_row = _row_at(table, design, 1.0, 1.0)
    return {"design": _public(design), "method": "grid", "runs": len(cases), "table": table, "best": best,
            "best_ignoring_margins": free, "at_design": design_row}


def _meets(row, pm_min: float = PM_MIN, gm_min: float = GM_MIN) -> bool:
    return bool(row["lin.stable"]) and row["lin.pm_deg"] >= pm_min and row["lin.gm_dB"] >= gm_min


def _row_at(table, design, a, b):
    kp, ki = KP_KI[design["controller"]]
    sel = table[np.isclose(table[f"gain.{kp}"], design["gains"][kp] * a) &
                np.isclose(table[f"gain.{ki}"], design["gains"][ki] * b)]
    return sel.iloc[0].to_dict() if len(sel) else None


def refine_optimize(drive: str, loop: str, fmu, max_runs: int = 16, controller: str | None = None,
                    params: dict | None = None, options: dict | None = None, step: float = 1e-3,
                    progress: Callable | None = None) -> dict:
    """Linear design, then Nelder-Mead over (log2 Kp scale, log2 Ki scale) by co-simulation.

    At most ``max_runs`` co-simulations.  A candidate that misses the target
    margins on the linear model (PM >= 45 deg, GM >= 6 dB, stable) is
    rejected without a co-simulation at cost 1e6 plus its distance from the
    start; a failed run also costs 1e6.  Runs in this process (one reused FMU
    instance).  Returns every co-simulated candidate and the rejection count.
    """
    from scipy.optimize import minimize

    design = linear_design(drive, loop, controller, params, step)
    kp, ki = KP_KI[design["controller"]]
    backend = LocalBackend(1)
    history, rejected = [], []
    cache: dict = {}

    def cost(x):
        a, b = 2.0 ** float(x[0]), 2.0 ** float(x[1])
        case = tuning_cases(design, [a], [b], params, options, step)[0]
        if case.key in cache:
            return cache[case.key]
        lin = linear_metrics(design["plant"], loop, _gain_obj(design, dict(case.gains)), step)
        if not (lin["stable"] and lin["pm_deg"] >= PM_MIN and lin["gm_dB"] >= GM_MIN):
            rejected.append({"kp_scale": a, "ki_scale": b, **lin})
            cache[case.key] = 1e6 + float(np.hypot(*x))
            return cache[case.key]
        if len(history) >= max_runs:
            return 1e6  # budget spent
        row = run_sweep([case], fmu, backend).iloc[0].to_dict()
        c = float(row["m.cost"]) if row["status"] == "ok" and math.isfinite(row.get("m.cost", math.nan)) else 1e6
        history.append({"case": case.key, "cost": c, "row": row})
        cache[case.key] = c
        failures = sum(h["cost"] >= 1e6 for h in history)
        if progress:
            progress(len(history), max_runs, failures)
        return c

    res = minimize(cost, x0=[0.0, 0.0], method="Nelder-Mead",
                   options={"maxfev": 4 * max_runs, "initial_simplex": [[0, 0], [1, 0], [0, 1]],
                            "xatol": 0.1, "fatol": 0.5})
    import pandas as pd

    table = _with_linear(pd.DataFrame([h["row"] for h in history]), design, step)
    table["meets_margins"] = True
    i = int(np.argmin([h["cost"] for h in history]))
    return {"design": _public(design), "method": "nelder-mead", "runs": len(history), "table": table,
            "best": table.iloc[i].to_dict(), "at_design": table.iloc[0].to_dict(),
            "rejected_by_margins": len(rejected), "converged": bool(res.success)}


#: Smallest rest oscillation counted as a limit cycle in the map [arcsec]: five counts of the
#: 2^26 table encoder (0.019 arcsec each).  Below it the motion is encoder-count dither.
LIMIT_CYCLE_ARCSEC = 0.1


def limit_cycle_map(drive: str, loop: str, fmu, kp_scales, ki_scales, backend=None, controller: str | None = None,
                    params: dict | None = None, options: dict | None = None, out=None, resume: bool = False,
                    progress: Callable | None = None, step: float = 1e-3,
                    threshold: float = LIMIT_CYCLE_ARCSEC) -> dict:
    """``rest`` experiment over Kp = s_p Kp0 x Ki = s_i Ki0 with the linear prediction at every point.

    A point has a limit cycle when the rest experiment finds a sustained
    oscillation with amplitude above ``threshold`` [arcsec] (column
    ``limit_cycle``).  Returns the table (rows in kp-major order) and a
    summary: the largest linear bandwidth among points that are linearly
    stable *and* free of limit cycles, and the same among linearly stable points.
    """
    design = linear_design(drive, loop, controller, params, step)
    kp, ki = KP_KI[design["controller"]]
    g = design["gains"]
    cases = [Case(drive=drive, loop=loop, experiment="rest", controller=design["controller"],
                  gains={kp: g[kp] * a, ki: g[ki] * b}, params=params or {}, options=options or {}, step=step)
             for a in kp_scales for b in ki_scales]
    table = run_sweep(cases, fmu, backend or LocalBackend(1), out=out, resume=resume, progress=progress)
    table = _with_linear(table, design, step)
    ok = table["status"] == "ok"
    stable = table["lin.stable"].astype(bool)
    amp = table["m.rest_amplitude_arcsec"] if "m.rest_amplitude_arcsec" in table else np.nan
    table["limit_cycle"] = ok & table["m.limit_cycle"].fillna(False).astype(bool) & (amp > threshold)
    cyc = table["limit_cycle"]
    quiet = ok & ~cyc
    if out is not None:
        save_table(table, Path(out))
    summary = {"points": len(table), "failed": int((~ok).sum()), "linearly_stable": int(stable.sum()),
               "threshold_arcsec": threshold, "limit_cycles": int(cyc.sum()),
               "limit_cycles_in_stable_region": int((stable & cyc).sum()),
               "min_amplitude_stable_arcsec": _min(table.loc[stable & ok, "m.rest_amplitude_arcsec"]),
               "max_bandwidth_stable_rad_s": _max(table.loc[stable, "lin.bandwidth_rad_s"]),
               "max_bandwidth_without_limit_cycle_rad_s": _max(table.loc[stable & quiet, "lin.bandwidth_rad_s"]),
               "max_bandwidth_with_margins_without_limit_cycle_rad_s": _max(
                   table.loc[quiet & table.apply(_meets, axis=1), "lin.bandwidth_rad_s"])}
    return {"design": _public(design), "kp": kp, "ki": ki, "kp_scales": list(kp_scales), "ki_scales": list(ki_scales),
            "table": table, "summary": summary}


def _max(series) -> float:
    return float(series.max()) if len(series) else float("nan")


def _min(series) -> float:
    return float(series.min()) if len(series) else float("nan")


def _public(design: dict) -> dict:
    return {k: v for k, v in design.items() if k != "plant"}
