"""The paper's dynamic study (sections 2.3-4) regenerated, and the nonlinear-dynamics checks that go past it.

The paper: "Nonlinear Dynamic Characteristics of a Double Worm Gear Anti-Backlash Drive Mechanism".

Every function returns plain data (dicts of floats, lists and arrays); the
figures are drawn by :mod:`harness.paper_plots` and the whole job is
:func:`run` (CLI ``python -m harness paper``).  Metric definitions:

* **periodic steady state** x_ss: the exact T-periodic solution of the RK4
  map, found by shooting (b = 0 makes the period map affine:
  y(T) = M y(0) + c, so y_ss(0) = (I - M)^-1 c).
* **transient duration** tau_t: the last tau at which the phase-space
  distance |(x, x') - (x_ss, x_ss')| exceeds ``BAND`` (1 %) of its value at
  tau = 0.
* **steady-state amplitude** A_ss: half the peak-to-peak of x_ss over one
  mesh period; A_dyn: max |x_ss - x_qs| about the quasi-static response
  x_qs = (f0 + F(tau)) / k(tau), the part that is vibration.
* **transient amplitude** (Table 4): max phase-space distance from x_ss over
  the first natural period, tau in [0, 2 pi].
"""
from __future__ import annotations

import math

import numpy as np

from harness.paper.oscillator import GearOscillator, reference, rk4
from harness.paper.floquet import floquet_exponent, monodromy, multipliers, stability_chart
from harness.paper.steady_state import classify, lyapunov
from harness.paper import bifurcation

#: The paper's Table 1 / section 3 values.
PAPER_VALUES = {"zeta": 0.05, "k_a": 0.1, "Omega": 0.043, "f0": 512.8, "f_a": 1538.4}
#: Decimal places the paper prints each value with.
PAPER_DECIMALS = {"zeta": 2, "k_a": 1, "Omega": 3, "f0": 1, "f_a": 1}
#: Section 3 initial condition x(0), x'(0).
X0 = (0.5, 0.5)
#: Fixed RK4 step in tau for the reproduction (the paper gives none).
H_PAPER = 0.02
#: Band defining the end of the transient (fraction of the initial distance from x_ss).
BAND = 0.01
#: Paper's Table 3 (zeta, transient duration ~tau, amplitude wording) and Table 4 (k_a, transient, steady).
TABLE3 = [(0.02, 180, "Moderate"), (0.06, 120, "Slightly reduced"), (0.10, 80, "Further reduced"),
          (0.15, 60, "Significantly reduced")]
TABLE4 = [(0.0, "Large initial oscillation", "Almost zero amplitude after transient; very smooth"),
          (0.05, "Moderate initial oscillation", "Small harmonic amplitude; stable"),
          (0.2, "Small initial oscillation", "Noticeable harmonic amplitude; still periodic"),
          (0.4, "Very small initial oscillation", "Response becomes quasi-periodic or chaotic; large amplitude fluctuations")]

#: Conventional gear with backlash, light excitation: the Kahraman & Singh (J. Sound Vib. 142(1), 1990)
#: form with the Kahraman & Singh (J. Sound Vib. 142(1), 1990) parameter set (x scaled by the half-gap b).
RATTLE_LIGHT = GearOscillator(zeta=0.05, Omega=0.5, f0=0.1, stiffness=(-0.2, -0.1, -0.05),
                              ste=(0.01, 0.004, 0.002), ste_phase=(math.pi / 2,) * 3, backlash=1.0)
#: Conventional gear with backlash, strong excitation: Kahraman & Singh's time-invariant clearance
#: oscillator x'' + 0.1 x' + f(x) = 0.1 + e1 Omega^2 sin(Omega tau), e1 = 0.5 (double-sided impacts).
RATTLE_STRONG = GearOscillator(zeta=0.05, Omega=1.0, f0=0.1, ste=(0.5,), backlash=1.0)
#: Mean mesh force the preload adds, in units of k_m b (the anti-backlash case keeps the gap b but the
#: preload holds the flank closed: 1000 N on the 1e7 N/m, 10 um mesh of the dimensional demonstration).
PRELOAD_F = 10.0


# --------------------------------------------------------------------------- Table 1
def paper_model(**overrides):
    """The DriveModel in the paper's single-mesh configuration."""
    from double_worm_drive.paper_configuration import PAPER_CONFIG
    from double_worm_drive.model import DriveModel

    return DriveModel({**PAPER_CONFIG, **overrides})


def table1() -> dict:
    """Derived parameters of the dimensional ``paper`` preset beside the paper's values."""
    from double_worm_drive.paper_configuration import dimensionless

    d = dimensionless(paper_model())
    rows = []
    for key, paper in PAPER_VALUES.items():
        nd = PAPER_DECIMALS[key]
        rows.append({"symbol": key, "derived": d[key], "rounded": round(d[key], nd), "paper": paper,
                     "match": round(d[key], nd) == paper})
    extra = [("m_e", 5.150, 3), ("F_m", 5128, 0), ("omega_0", 1393.466, 3), ("omega_e", 60.319, 3)]
    for key, paper, nd in extra:
        rows.append({"symbol": key, "derived": d[key], "rounded": round(d[key], nd), "paper": paper,
                     "match": round(d[key], nd) == paper})
    return {"rows": rows, "derived": d}


def paper_oscillator(d: dict | None = None, **changes) -> GearOscillator:
    """Eq. (10) with one STE harmonic and the derived (unrounded) parameters; ``changes`` override fields."""
    d = d or table1()["derived"]
    osc = GearOscillator(zeta=d["zeta"], Omega=d["Omega"], f0=d["f0"], stiffness=(d["k_a"],), ste=(d["f_a"],),
                         ste_weight="paper")
    return osc.with_(**changes) if changes else osc


def with_ka(osc: GearOscillator, k_a: float) -> GearOscillator:
    return osc.with_(stiffness=(k_a,))


# --------------------------------------------------------------------------- eq. (10), RK4 vs reference
def solve(osc: GearOscillator, tau_end: float = 600.0, h: float = H_PAPER, y0=X0) -> dict:
    """RK4 at step h and the DOP853 reference (rtol 1e-11) on the same grid; relative max error."""
    tau, x, v = rk4(osc, y0, tau_end, h)
    xr, vr = reference(osc, y0, tau)
    err = float(np.max(np.abs(x - xr)) / np.max(np.abs(xr)))
    return {"tau": tau, "x": x, "v": v, "x_ref": xr, "v_ref": vr, "h": float(tau[1] - tau[0]), "error": err}


def convergence(osc: GearOscillator, steps=(0.2, 0.1, 0.05, 0.02), tau_end: float = 300.0) -> list[dict]:
    """RK4 error against the reference for several steps (order check: error ~ h^4)."""
    out = []
    for h in steps:
        tau, x, _ = rk4(osc, X0, tau_end, h, every=max(1, int(round(1.0 / h))))
        xr, _ = reference(osc, X0, tau)
        out.append({"h": h, "error": float(np.max(np.abs(x - xr)) / np.max(np.abs(xr)))})
    return out


# --------------------------------------------------------------------------- STE term
def ste_forms(d: dict | None = None, harmonics: int = 3) -> dict:
    """The STE excitation as printed (f_a Omega^2 sum sin n Omega tau) vs from -m_e eps'' (sum n^2 Omega^2 f_a,n).

    With one harmonic both are f_a Omega^2 sin(Omega tau): identical responses
    (``one_harmonic_difference``).  With ``harmonics`` equal amplitudes
    eps_n = eps_1 (the only reading of the printed sum) the forcing peaks differ.
    """
    base = paper_oscillator(d)
    one_p, one_i = base, base.with_(ste_weight="inertial")
    _, xp, _ = rk4(one_p, X0, 300.0, H_PAPER)
    _, xi, _ = rk4(one_i, X0, 300.0, H_PAPER)
    fa = base.ste[0]
    many_p = base.with_(ste=(fa,) * harmonics)
    many_i = many_p.with_(ste_weight="inertial")
    tau = np.linspace(0, base.period, 4001)
    peaks = {name: float(np.max(np.abs(o.excitation_at(tau)))) for name, o in (("paper", many_p), ("inertial", many_i))}
    return {"one_harmonic_difference": float(np.max(np.abs(xp - xi))),
            "forcing_peak_one_harmonic": float(fa * base.Omega ** 2),
            "forcing_peak": peaks, "harmonics": harmonics,
            "ratio_n2_to_printed": [n * n for n in range(1, harmonics + 1)]}


# --------------------------------------------------------------------------- Tables 3 and 4
def periodic_orbit(osc: GearOscillator, h: float = H_PAPER) -> list[float]:
    """Initial state of the T-periodic solution of the (b = 0) RK4 map, by affine shooting.

    RK4 applied to a linear system is an affine map over one period,
    y(T) = M y(0) + c, so the periodic orbit starts at (I - M)^-1 c.
    """
    if osc.backlash != 0:
        raise ValueError("affine shooting needs the linear system: backlash must be 0")
    T = osc.period
    n = int(math.ceil(T / h))
    c = _flow(osc, [0.0, 0.0], T, n)
    M = np.column_stack([_flow(osc, e, T, n) - c for e in ([1.0, 0.0], [0.0, 1.0])])
    return np.linalg.solve(np.eye(2) - M, c).tolist()


def _flow(osc, y, T, n):
    _, xs, vs = rk4(osc, y, T, T / n, every=n)
    return np.array([xs[-1], vs[-1]])


def response_metrics(osc: GearOscillator, tau_end: float = 600.0, h: float = H_PAPER, y0=X0) -> dict:
    """Transient duration, transient amplitude and steady-state amplitudes (module docstring)."""
    T = osc.period
    n = int(math.ceil(T / h))
    h = T / n  # whole periods, so x_ss repeats on the grid
    tau, x, v = rk4(osc, y0, tau_end, h)
    yss = periodic_orbit(osc, h)
    _, xs, vs = rk4(osc, yss, tau[-1], h)
    dist = np.hypot(x - xs, v - vs)
    over = np.nonzero(dist > BAND * dist[0])[0]
    t_t = float(tau[over[-1]]) if len(over) else 0.0
    one = slice(0, n + 1)
    xp = xs[one]
    x_qs = (osc.f0 + osc.excitation_at(tau[one])) / osc.stiffness_at(tau[one])
    first = tau <= 2 * math.pi
    return {"transient_duration": t_t, "zeta_tau": osc.zeta * t_t, "transient_amplitude": float(dist[first].max()),
            "ss_amplitude": float((xp.max() - xp.min()) / 2), "ss_mean": float(xp.mean()),
            "ss_dynamic": float(np.max(np.abs(xp - x_qs))), "tau_end": float(tau[-1]),
            "settled": bool(t_t < 0.9 * tau[-1]), "tau": tau, "x": x, "x_ss": xs}


def _case_classification(osc: GearOscillator, y0=X0) -> dict:
    c = classify(osc, y0, settle_periods=30, sample_periods=16, lyap_periods=20)
    return {k: c[k] for k in ("label", "lyapunov", "poincare_period", "harmonic_fraction", "impacts")} | {
        "floquet_exponent": floquet_exponent(osc)}


def table3(base: GearOscillator, tau_end: float = 600.0, classify_cases: bool = True) -> list[dict]:
    """Table 3 regenerated: transient duration and steady amplitude against zeta, with verdicts.

    Each row also carries its time histories ``tau``, ``x`` and ``x_ss`` (Fig. 5).
    """
    rows = []
    for zeta, t_paper, words in TABLE3:
        m = response_metrics(base.with_(zeta=zeta), tau_end)
        row = {"zeta": zeta, "paper_transient": t_paper, "paper_amplitude": words,
               **{k: m[k] for k in ("transient_duration", "zeta_tau", "ss_amplitude", "ss_dynamic", "ss_mean", "settled",
                                    "tau", "x", "x_ss")}}
        if classify_cases:
            row["classification"] = _case_classification(base.with_(zeta=zeta))
        rows.append(row)
    a0 = rows[0]["ss_amplitude"]
    for i, r in enumerate(rows):
        r["amplitude_change"] = r["ss_amplitude"] / a0 - 1
        rel = r["transient_duration"] / r["paper_transient"] - 1
        trend = i == 0 or r["transient_duration"] < rows[i - 1]["transient_duration"]
        t_verdict = "reproduces" if abs(rel) <= 0.25 else ("qualitative only" if trend else "does not reproduce")
        if i == 0:
            a_verdict = "reproduces"  # reference row: no claim of its own
        else:
            a_verdict = "reproduces" if r["ss_amplitude"] < (1 - 0.02) * rows[i - 1]["ss_amplitude"] else "does not reproduce"
        order = ["reproduces", "qualitative only", "does not reproduce"]
        r["verdict"] = max(t_verdict, a_verdict, key=order.index)
        r["evidence"] = (f"tau_t = {r['transient_duration']:.0f} ({100 * rel:+.0f} % vs paper), zeta tau_t = "
                         f"{r['zeta_tau']:.2f}; A_ss = {r['ss_amplitude']:.2f} "
                         f"({100 * r['amplitude_change']:+.2f} % vs zeta = 0.02)")
    return rows


def table4(base: GearOscillator, tau_end: float = 600.0, classify_cases: bool = True) -> list[dict]:
    """Table 4 regenerated: transient amplitude and steady-state behaviour against k_a, with verdicts.

    Each row also carries its time histories ``tau``, ``x`` and ``x_ss`` (Fig. 6).

    Verdict rules (row verdict = the worse of its two columns): the
    transient column reproduces when the transient amplitude falls with k_a
    and stays within the paper's word relative to k_a = 0 (moderate <= 0.75,
    small <= 0.5, very small <= 0.25 of it); falling alone is qualitative
    only.  The steady column needs the periodic / non-periodic claim to match
    the classification (else does not reproduce) and the amplitude word to
    match A_ss / mean (almost zero < 2 %, small < 10 %, noticeable >= 10 %,
    large >= 25 %; else qualitative only).
    """
    rows = []
    for k_a, t_words, s_words in TABLE4:
        osc = with_ka(base, k_a)
        m = response_metrics(osc, tau_end)
        row = {"k_a": k_a, "paper_transient": t_words, "paper_steady": s_words,
               **{k: m[k] for k in ("transient_amplitude", "ss_amplitude", "ss_dynamic", "ss_mean", "transient_duration",
                                    "tau", "x", "x_ss")}}
        row["relative_amplitude"] = row["ss_amplitude"] / row["ss_mean"]
        row["classification"] = _case_classification(osc) if classify_cases else {
            "label": "period-1", "floquet_exponent": floquet_exponent(osc), "lyapunov": float("nan")}
        rows.append(row)
    transient_word = {0.0: ("large", 1.0), 0.05: ("moderate", 0.75), 0.2: ("small", 0.5), 0.4: ("very small", 0.25)}
    steady_word = {0.0: ("almost zero", lambda r: r < 0.02), 0.05: ("small", lambda r: r < 0.10),
                   0.2: ("noticeable", lambda r: r >= 0.10), 0.4: ("large", lambda r: r >= 0.25)}
    order = ["reproduces", "qualitative only", "does not reproduce"]
    a0 = rows[0]["transient_amplitude"]
    for i, r in enumerate(rows):
        r["transient_ratio"] = r["transient_amplitude"] / a0
        falls = i == 0 or r["transient_amplitude"] < rows[i - 1]["transient_amplitude"]
        t_word, limit = transient_word[r["k_a"]]
        t_verdict = ("reproduces" if falls and r["transient_ratio"] <= limit else
                     "qualitative only" if falls else "does not reproduce")
        claims_periodic = "quasi-periodic" not in r["paper_steady"]
        is_periodic = r["classification"]["label"].startswith("period")
        s_word, ok = steady_word[r["k_a"]]
        s_verdict = ("does not reproduce" if claims_periodic != is_periodic else
                     "reproduces" if ok(r["relative_amplitude"]) else "qualitative only")
        r["verdict"] = max(t_verdict, s_verdict, key=order.index)
        c = r["classification"]
        r["evidence"] = (f"{c['label']}, Floquet/Lyapunov exponent {c['floquet_exponent']:+.4f}; "
                         f"A_ss = {r['ss_amplitude']:.1f} = {100 * r['relative_amplitude']:.1f} % of the mean "
                         f"('{s_word}'); transient amplitude {r['transient_amplitude']:.0f} = "
                         f"{r['transient_ratio']:.2f} of k_a = 0 ('{t_word}')")
    return rows


# --------------------------------------------------------------------------- Floquet
def floquet_study(base: GearOscillator, Omegas=None, kas=None, steps: int = 1500) -> dict:
    """Stability chart over (Omega, k_a) at the paper's zeta, plus the paper's point and Table 4 points."""
    Omegas = np.geomspace(0.02, 4.0, 240) if Omegas is None else np.asarray(Omegas)
    kas = np.linspace(0.0, 1.0, 81) if kas is None else np.asarray(kas)
    chart = stability_chart(base.zeta, Omegas, kas, steps)
    points = []
    for k_a in [0.0, 0.05, 0.1, 0.2, 0.4]:
        osc = with_ka(base, k_a)
        mu = multipliers(monodromy(osc))
        points.append({"k_a": k_a, "Omega": osc.Omega, "mu_abs": [float(abs(m)) for m in mu],
                       "exponent": float(np.log(abs(mu[0])) / osc.period), "minus_zeta": -osc.zeta})
    unstable = chart["mu_max"] > 1
    first_tongue = None
    if unstable.any():
        cols = np.nonzero(unstable.any(axis=0))[0]
        first_tongue = float(chart["Omega"][cols].min())
    return {"chart": chart, "points": points, "lowest_unstable_Omega": first_tongue, "zeta": base.zeta}


# --------------------------------------------------------------------------- gear rattle vs preloaded
def rattle_study(Omegas_light, Omegas_strong, lyap_Omegas, settle: int = 80, sample: int = 48,
                 lyap_periods: int = 200, progress=None) -> dict:
    """Up/down sweeps for the two conventional (backlash) cases and their preloaded counterparts.

    Preloaded counterpart: same oscillator and gap, mean load f0 + PRELOAD_F.
    Also the largest Lyapunov exponent along the strong case's Omega axis.
    """
    cases = {"light": (RATTLE_LIGHT, Omegas_light), "strong": (RATTLE_STRONG, Omegas_strong)}
    out = {}
    for name, (osc, grid) in cases.items():
        pre = osc.with_(f0=osc.f0 + PRELOAD_F)
        out[name] = {"conventional": bifurcation.up_down(osc, grid, (osc.f0 + 1.0, 0.0), settle_periods=settle,
                                                        sample_periods=sample),
                     "preloaded": bifurcation.up_down(pre, grid, (pre.f0 + 1.0, 0.0), settle_periods=settle,
                                                      sample_periods=sample)}
        for kind in ("conventional", "preloaded"):
            out[name][kind]["hysteresis"] = bifurcation.hysteresis(out[name][kind])
        if progress:
            progress(name)
    lam = []
    for W in lyap_Omegas:
        for kind, o in (("conventional", RATTLE_STRONG), ("preloaded", RATTLE_STRONG.with_(f0=RATTLE_STRONG.f0 + PRELOAD_F))):
            r = lyapunov(o.with_(Omega=float(W)), (o.f0 + 1.0, 0.0), settle_periods=100, periods=lyap_periods)
            lam.append({"Omega": float(W), "kind": kind, "exponent": r["exponent"]})
    out["lyapunov"] = lam
    return out


def section_and_spectrum(osc: GearOscillator, settle: int = 200, sample: int = 400) -> dict:
    """Poincare section, phase portrait and FFT at one operating point, with the classification."""
    c = classify(osc, (osc.f0 + 1.0, 0.0), settle_periods=settle, sample_periods=sample, lyap_periods=300)
    run = c.pop("run")
    spec = c.pop("spectrum")
    return {"classification": c, "poincare": run["poincare"], "tau": run["tau"], "x": run["x"], "v": run["v"],
            "freq": spec["freq"], "amplitude": spec["amplitude"]}


# --------------------------------------------------------------------------- dimensional model
#: Dimensional operating point mapped onto RATTLE_STRONG: the paper preset's mesh (k_m = 1e7 N/m,
#: m_e = 5.15 kg) with a 10 um half-gap, STE eps1 = 5 um, torque for f0 = 0.1, speed for Omega = 1.
RATTLE_LENGTH = 10e-6  #: l = b [m]


def rattle_config(backlash: float = RATTLE_LENGTH) -> dict:
    """Single-mesh DriveModel configuration (custom preset) that maps onto RATTLE_STRONG."""
    from double_worm_drive.paper_configuration import PAPER_CONFIG
    from double_worm_drive.presets import paper_preset

    p = paper_preset()
    return {**PAPER_CONFIG, "preset": "custom", "custom.pinionRadius": p["pinion_radius"],
            "custom.wheelRadius": p["wheel_radius"], "custom.meanStiffness": p["mean_stiffness"],
            "custom.stiffnessRatio": 0.0, "custom.ste1.amplitude": RATTLE_STRONG.ste[0] * RATTLE_LENGTH,
            "custom.ste2.amplitude": 0.0, "custom.ste3.amplitude": 0.0, "mesh.backlash": backlash,
            "mesh.dampingRatio": RATTLE_STRONG.zeta}


def run_dimensional(config: dict, torque: float, speed: float, length: float, y0, periods: int,
                    per_period: int = 128, perturb: float = 0.0) -> dict:
    """Run the DriveModel from the dimensionless start y0 for ``periods`` mesh periods.

    One RK4 step per sample, per_period samples a mesh period.  Returns
    x(tau) = (delta - eps) / l, the model's own dimensionless parameters, the
    model (for continuation) and the mesh period T [s].  ``perturb`` is added to x(0).
    """
    from double_worm_drive.paper_configuration import dimensionless, start, x_dimensionless
    from double_worm_drive.model import DriveModel

    d = dimensionless(DriveModel(config), torque, speed, length)
    T = 2 * math.pi / d["omega_e"]
    h = T / per_period
    model = DriveModel({**config, "solver.internalStep": h})
    d = start(model, y0[0] + perturb, y0[1], torque=torque, speed=speed, length=length)
    xs = [x_dimensionless(model, length=length)]
    for _ in range(periods * per_period):
        model.advance(h)
        xs.append(x_dimensionless(model, length=length))
    tau = np.arange(len(xs)) * h * d["omega_0"]
    return {"tau": tau, "x": np.array(xs), "dimensionless": d, "model": model, "T": T, "h": h}


def dimensional_study(periods_paper: float = 300.0, rattle_periods: int = 250) -> dict:
    """The dimensionless phenomena at one operating point each, in the multi-DOF model core.

    1. The paper's point (b = 0): DriveModel vs eq. (10) RK4.
    2. The conventional gear with a 10 um half-gap at the strong-rattle point
       (Omega = 1): chaotic, double-sided impacts.
    3. The same gear and speed with the preload's mean mesh force (1000 N):
       contact never lost, period-1.
    """
    from double_worm_drive.paper_configuration import PAPER_CONFIG, dimensionless, start, x_dimensionless
    from harness.paper.steady_state import impact_regime, poincare_period, spectrum
    from double_worm_drive.model import DriveModel

    out = {}
    model = DriveModel(PAPER_CONFIG)
    d = start(model, *X0)
    w0 = d["omega_0"]
    step = 2.5e-4  # s: two internal steps per sample, 0.35 in tau
    n = int(math.ceil(periods_paper / w0 / step))
    xm = [x_dimensionless(model)]
    for _ in range(n):
        model.advance(step)
        xm.append(x_dimensionless(model))
    tau = np.arange(n + 1) * step * w0
    xr, _ = reference(paper_oscillator(), X0, tau)
    out["paper"] = {"tau": tau, "x_model": np.array(xm), "x_eq10": xr,
                    "error": float(np.max(np.abs(np.array(xm) - xr)) / np.max(np.abs(xr)))}

    cfg = rattle_config()
    probe = DriveModel(cfg)
    d0 = dimensionless(probe, torque=1.0, speed=1.0, length=RATTLE_LENGTH)
    speed = RATTLE_STRONG.Omega * d0["omega_0"] / probe.params["gear.pinionTeeth"]
    for name, f0 in (("conventional", RATTLE_STRONG.f0), ("preloaded", RATTLE_STRONG.f0 + PRELOAD_F)):
        torque = f0 * d0["m_e"] * RATTLE_LENGTH * d0["omega_0"] ** 2 * probe.constants.r1
        y0 = (f0 + 1.0, 0.0)
        a = run_dimensional(cfg, torque, speed, RATTLE_LENGTH, y0, rattle_periods)
        dd = a["dimensionless"]
        osc = RATTLE_STRONG.with_(f0=dd["f0"], Omega=dd["Omega"], zeta=dd["zeta"], ste=(dd["f_a"],),
                                  backlash=dd["b"])
        settle = rattle_periods // 2
        per = 128
        x = a["x"][settle * per:]
        pts = np.column_stack([x[::per], np.zeros(len(x[::per]))])
        spec = spectrum(a["tau"][settle * per:], x, dd["Omega"])
        lam = _dimensional_lyapunov(cfg, torque, speed, y0, rattle_periods // 2)
        ref = classify(osc, y0, settle_periods=settle, sample_periods=rattle_periods - settle, lyap_periods=200)
        out[name] = {"torque": torque, "speed": speed, "dimensionless": {k: dd[k] for k in ("zeta", "Omega", "f0", "f_a", "b")},
                     "mean_force": dd["F_m"], "poincare_x": x[::per].tolist(), "period": poincare_period(pts),
                     "impacts": impact_regime(x, dd["b"]), "harmonic_fraction": spec["harmonic_fraction"],
                     "lyapunov": lam, "x_min": float(x.min()), "x_max": float(x.max()),
                     "reference": {k: ref[k] for k in ("label", "lyapunov", "impacts", "harmonic_fraction")},
                     "tau": a["tau"][settle * per:], "x": x}
    return out


def _dimensional_lyapunov(cfg, torque, speed, y0, periods, per_period: int = 128, d0: float = 1e-6) -> float:
    """Largest Lyapunov exponent of the DriveModel [per unit tau], two-trajectory (Benettin) method.

    Separation norm: every angle in units of l / r (r = r2 for the table,
    r1 for the small gear), every rate in units of omega_0 l / r; the
    separation is renormalised to d0 after each mesh period.  The free
    rigid-body rotation of the gear pair is a neutral direction, so a
    periodic motion gives ~0 here, not -zeta.
    """
    from double_worm_drive.model import DriveModel

    a = run_dimensional(cfg, torque, speed, RATTLE_LENGTH, y0, periods // 2, per_period)  # settle
    m1 = a["model"]
    m2 = DriveModel({**cfg, "solver.internalStep": a["h"]})
    m2.set_state(m1.get_state())
    m2.set_inputs(*m1.inputs)
    w0 = a["dimensionless"]["omega_0"]
    n = m1.layout.n_coords
    radii = [m1.constants.r2] + [m1.constants.r1] * (n - 1)
    scale = [RATTLE_LENGTH / r for r in radii] + [RATTLE_LENGTH * w0 / r for r in radii]
    x2 = m2.state
    x2[0] += d0 * scale[0]
    m2.state = x2

    def dist():
        return math.sqrt(sum(((p - q) / s) ** 2 for p, q, s in zip(m1.state, m2.state, scale)))

    total = 0.0
    for _ in range(periods):
        for _ in range(per_period):
            m1.advance(a["h"])
            m2.advance(a["h"])
        dd = dist()
        total += math.log(dd / d0)
        m2.state = [p + (q - p) * d0 / dd for p, q in zip(m1.state, m2.state)]
    return total / (periods * a["T"] * w0)
