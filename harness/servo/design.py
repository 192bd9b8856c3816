"""Linearised plant and PID gain design with python-control.

The linear plant is a two-mass model derived from the same parameters as the
FMU (through the pure model in ``fmu_src``):

* motor side, referred to the table: J1 = n_motors J_m N^2 (N = i_w r2/r1);
* load side: J2 = I_t + n_chains I_p (r2/r1)^2 (small gears and wheels move with the table
  through the stiff gear mesh);
* drive stiffness K at the table: static condensation of the model's
  stiffness matrix with the motors held and every friction element sliding
  (no stick springs), i.e. worm meshes, axial supports, preload spring and
  gear meshes at k_m;
* damping c from the mesh damping ratio on that two-mass mode.

Input: total motor torque u [N.m] (applied as N u at the table side, no
efficiency loss: the loss only lowers the loop gain, so margins computed
without it are the conservative ones).  Outputs: the table angle (fully
closed loop) or the motor angle divided by N (semi-closed loop).  Worm and
bearing friction are not in the linear model; they are the nonlinear
disturbances the co-simulation measures.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import numpy as np
from double_worm_drive.constants import drive_constants
from double_worm_drive.linearisation import two_mass_parameters
from double_worm_drive.parameters import validate

from harness.servo.controllers import CascadeGains, PIDGains
from harness.servo.defaults import GM_MIN, PM_MIN


@dataclass(frozen=True)
class TwoMass:
    """Two-mass drive model referred to the table [kg.m2, N.m/rad, N.m.s/rad] and total ratio N."""

    J1: float
    J2: float
    K: float
    c: float
    N: float

    @property
    def resonance(self) -> float:
        """Anti-resonance-free natural frequency sqrt(K (J1 + J2) / (J1 J2)) [rad/s]."""
        return math.sqrt(self.K * (self.J1 + self.J2) / (self.J1 * self.J2))

    def state_space(self, loop: str) -> ct.StateSpace:
        """The plant in state space, x = [theta1, theta2, omega1, omega2]; output as :meth:`plant`.

        ``loop="both"`` gives the two outputs [motor angle / N, table angle].
        """
        J1, J2, K, c, N = self.J1, self.J2, self.K, self.c, self.N
        a = np.array([[0, 0, 1, 0], [0, 0, 0, 1],
                      [-K / J1, K / J1, -c / J1, c / J1], [K / J2, -K / J2, c / J2, -c / J2]])
        b = np.array([[0.0], [0.0], [N / J1], [0.0]])
        rows = {"semi": [[1.0, 0, 0, 0]], "full": [[0, 1.0, 0, 0]], "both": [[1.0, 0, 0, 0], [0, 1.0, 0, 0]]}
        if loop not in rows:
            raise ValueError(f"loop must be 'semi' or 'full', not {loop!r}")
        cmat = np.array(rows[loop])
        return ct.ss(a, b, cmat, np.zeros((len(cmat), 1)))

    def plant(self, loop: str) -> ct.TransferFunction:
        """Table angle [rad] (``"full"``) or motor angle / N (``"semi"``) per motor torque u [N.m]."""
        J1, J2, K, c, N = self.J1, self.J2, self.K, self.c, self.N
        den = np.polymul([1, 0, 0], [J1 * J2, c * (J1 + J2), K * (J1 + J2)])
        num = [N * c, N * K] if loop == "full" else [N * J2, N * c, N * K]
        if loop not in ("full", "semi"):
            raise ValueError(f"loop must be 'semi' or 'full', not {loop!r}")
        return ct.tf(num, den)


def two_mass_model(params: dict) -> TwoMass:
    """The :class:`TwoMass` model of the drive described by FMU ``params``.

    The stiffness is the static condensation of the frictionless model with
    the motors held (``double_worm_drive.linearisation.two_mass_parameters``).
    """
    frictionless = validate({**params, "worm.frictionCoefficient": 0.0, "worm.staticFrictionCoefficient": 0.0,
                             "table.coulombTorque": 0.0, "table.staticTorque": 0.0})
    tm = two_mass_parameters(drive_constants(frictionless), frictionless["mesh.dampingRatio"])
    return TwoMass(tm["J1"], tm["J2"], tm["K"], tm["c"], tm["N"])


def pid_for_bandwidth(model: TwoMass, omega_c: float, tf_ratio: float = 10.0) -> PIDGains:
    """PID gains [per rad of table error] placing the crossover near ``omega_c`` [rad/s].

    Rigid-body tuning on J = J1 + J2: the PD zero at omega_c / 3, the
    integrator zero at omega_c / 10 and the derivative filter at
    tf_ratio * omega_c, giving about 50 deg of phase margin before the
    sampling delay and the resonance (checked by :func:`margins`).
    """
    J = (model.J1 + model.J2) / model.N  # per motor-torque unit
    kd = J * omega_c / math.sqrt(3.0)
    kp = kd * omega_c / 3.0
    ki = kp * omega_c / 10.0
    return PIDGains(kp=kp, ki=ki, kd=kd, tf=1.0 / (tf_ratio * omega_c))


def _response(sys: ct.LTI, w: np.ndarray, dt: float) -> np.ndarray:
    """Frequency response of a discrete SISO system at z = exp(j w dt), evaluated in state space.

    C (zI - A)^-1 B + D, solved for all frequencies at once (a batched solve;
    transfer-function polynomials lose their accuracy near z = 1 at small dt).
    """
    ss = ct.ss(sys)
    z = np.exp(1j * w * dt)
    d = complex(np.asarray(ss.D).reshape(-1)[0])
    if ss.nstates == 0:
        return np.full(len(w), d)
    a, b, c = np.asarray(ss.A), np.asarray(ss.B), np.asarray(ss.C)
    m = z[:, None, None] * np.eye(len(a)) - a
    x = np.linalg.solve(m, np.broadcast_to(b, (len(w),) + b.shape))
    return (c @ x)[:, 0, 0] + d


def _frequency_grid(dt: float, points: int = 20000) -> np.ndarray:
    return np.logspace(-1, math.log10(math.pi / dt) - 1e-4, points)


def response_margins(w: np.ndarray, resp: np.ndarray) -> dict:
    """Gain margin [dB], phase margin [deg] and crossover [rad/s] from a loop frequency response.

    The phase is referred so that its low-frequency end sits at -90 deg per
    integrator (the loop type, read from the low-frequency slope of |L|).  A
    loop of type 2 or more with lead is conditionally stable, so the gain
    margin reported is the *upper* one: at the first -180 deg phase crossing
    above the gain crossover.
    """
    mag = np.abs(resp)
    phase = np.degrees(np.unwrap(np.angle(resp)))
    loop_type = int(round(-math.log10(mag[1] / mag[0]) / math.log10(w[1] / w[0])))
    phase -= 360.0 * np.round((phase[0] + 90.0 * loop_type) / 360.0)
    cross = np.nonzero((mag[:-1] >= 1.0) & (mag[1:] < 1.0))[0]
    k = cross[-1] if len(cross) else None
    wc = float(w[k]) if k is not None else float("nan")
    pm = float(180.0 + phase[k]) if k is not None else float("nan")
    above = np.nonzero((np.arange(len(w) - 1) > (k if k is not None else -1))
                       & ((phase[:-1] + 180.0) * (phase[1:] + 180.0) <= 0))[0]
    gm = float(-20 * np.log10(mag[above[0]])) if len(above) else float("inf")
    return {"gain_margin_dB": gm, "phase_margin_deg": pm, "crossover_rad_s": wc}


def _bandwidth(w: np.ndarray, closed: np.ndarray) -> float:
    below = np.nonzero(np.abs(closed) < 1.0 / math.sqrt(2))[0]
    return float(w[below[0]]) if len(below) else float("nan")


def _stable(closed: ct.StateSpace, ignore_integrators: int = 0) -> bool:
    """All closed-loop poles inside the unit circle, except ``ignore_integrators`` poles at z = 1."""
    poles = np.linalg.eigvals(closed.A) if closed.nstates else np.array([])
    at_one = np.abs(poles - 1.0) < 1e-6
    if np.sum(at_one) > ignore_integrators:
        return False
    return bool(np.all(np.abs(poles[~at_one]) < 1.0))


def loop_margins(loop: ct.LTI, dt: float) -> dict:
    """Margins, bandwidth [rad/s] and stability of a discrete unity-feedback loop L (state space)."""
    w = _frequency_grid(dt)
    resp = _response(loop, w, dt)
    out = response_margins(w, resp)
    out["bandwidth_rad_s"] = _bandwidth(w, resp / (1 + resp))
    out["stable"] = _stable(ct.feedback(ct.ss(loop), 1))
    return out


def margins(model: TwoMass, gains: PIDGains, dt: float, loop: str) -> dict:
    """Gain margin [dB], phase margin [deg], crossover [rad/s] and closed-loop bandwidth [rad/s].

    The loop is discrete: c2d(C, tustin) times c2d(P, zoh) at the sample time
    ``dt``, assembled and evaluated in state space (transfer-function
    polynomials lose their accuracy near z = 1 at small ``dt``).  A PID around
    a double integrator is conditionally stable (the phase is below -180 deg
    at low frequency), so the gain margin reported is the *upper* one: at the
    first -180 deg phase crossing above the gain crossover.  Stability is
    checked from the closed-loop poles.
    """
    c_d = _discrete_controller(gains, dt)
    p_d = ct.c2d(model.state_space(loop), dt, "zoh")
    return loop_margins(ct.series(c_d, p_d), dt)


def _discrete_controller(gains: PIDGains, dt: float) -> ct.StateSpace:
    """Tustin discretisation of a PID as a state-space system.

    A pure gain (ki = kd = 0) becomes a static gain: python-control's
    ss(c2d(tf)) would carry a spurious state at z = 1 (A = 1, C = 0) that
    reads as a closed-loop pole on the unit circle.
    """
    if not gains.ki and not gains.kd:
        return _gain([[gains.kp]], dt)
    return ct.ss(ct.c2d(gains.transfer_function(), dt, "tustin"))


def _differentiator(dt: float) -> ct.StateSpace:
    """Backward difference (u_k - u_{k-1}) / dt as a discrete state-space system."""
    return ct.ss([[0.0]], [[1.0]], [[-1.0 / dt]], [[1.0 / dt]], dt)


def _gain(matrix, dt: float) -> ct.StateSpace:
    m = np.atleast_2d(np.asarray(matrix, dtype=float))
    return ct.ss(np.zeros((0, 0)), np.zeros((0, m.shape[1])), np.zeros((m.shape[0], 0)), m, dt)


def cascade_margins(model: TwoMass, gains: CascadeGains, dt: float, loop: str,
                    check_stability: bool = True) -> tuple[dict, dict]:
    """Margins of the velocity loop and of the position loop of the P-PI cascade.

    Velocity loop (broken at the torque): L_v = C_v(z) D(z) P_semi(z), with
    D the backward difference of the sampled motor angle / N that the harness
    uses as speed.  Position loop (broken at the position measurement of
    ``loop``): L_p = Kv P_loop(z) C_v / (1 + L_v).  Both are evaluated point
    by point in frequency from state-space pieces; stability comes from the
    poles of the assembled closed loops (the velocity loop alone leaves the
    position integrator at z = 1).
    """
    w = _frequency_grid(dt, 4000)
    c_v = _discrete_controller(gains.velocity_pi, dt)
    p_semi = ct.c2d(model.state_space("semi"), dt, "zoh")
    p_loop = p_semi if loop == "semi" else ct.c2d(model.state_space(loop), dt, "zoh")
    g_v = ct.series(p_semi, _differentiator(dt))
    r_c = _response(c_v, w, dt)
    l_v = r_c * _response(g_v, w, dt)
    inner = response_margins(w, l_v)
    inner["bandwidth_rad_s"] = _bandwidth(w, l_v / (1 + l_v))
    inner["stable"] = _stable(ct.feedback(ct.series(c_v, g_v), 1), ignore_integrators=1) if check_stability else None
    l_p = gains.kv * _response(p_loop, w, dt) * r_c / (1 + l_v)
    outer = response_margins(w, l_p)
    outer["bandwidth_rad_s"] = _bandwidth(w, l_p / (1 + l_p))
    if check_stability:
        outer["stable"] = _stable(cascade_closed_loop(model, gains, dt, loop))
    return inner, outer


def cascade_closed_loop(model: TwoMass, gains: CascadeGains, dt: float, loop: str) -> ct.StateSpace:
    """Discrete closed loop of the cascade from the position reference [rad] to [motor angle / N, table angle].

    u = C_v(z) (Kv (r - y_loop) - D(z) y_semi), the reference velocity
    feed-forward left out (a step reference has none after its first sample).
    """
    c_v = _discrete_controller(gains.velocity_pi, dt)
    plant2 = ct.c2d(model.state_space("both"), dt, "zoh")
    select = np.array([[1.0, 0.0], [0.0, 0.0]])
    select[1, 0 if loop == "semi" else 1] = 1.0
    sensors = ct.series(_gain(select, dt), ct.append(_differentiator(dt), _gain([[gains.kv]], dt)),
                        _gain([[1.0, 1.0]], dt))
    return ct.series(_gain([[gains.kv]], dt), ct.feedback(ct.series(c_v, plant2), sensors))


def design(params: dict, loop: str, dt: float = 1e-3, pm_min: float = PM_MIN, gm_min: float = GM_MIN) -> dict:
    """Largest-bandwidth PID of the :func:`pid_for_bandwidth` family meeting the margins.

    Scans the target crossover over a logarithmic grid up to a tenth of the
    Nyquist frequency (pi / (10 dt), 314 rad/s at 1 ms): the linear model
    leaves out the worm and pinion modes above Nyquist (7000-19000 rad/s),
    which a faster loop would alias.  Returns the gains, the margins and the
    number of designs evaluated.
    """
    model = two_mass_model(params)
    best = None
    grid = np.logspace(0, math.log10(0.1 * math.pi / dt), 60)
    for omega_c in grid:
        gains = pid_for_bandwidth(model, float(omega_c))
        m = margins(model, gains, dt, loop)
        if m["stable"] and m["phase_margin_deg"] >= pm_min and m["gain_margin_dB"] >= gm_min:
            best = (gains, m, float(omega_c))
    if best is None:
        raise ValueError("no PID of the family meets the margins")
    gains, m, omega_c = best
    return {"gains": gains, "margins": m, "target_crossover_rad_s": omega_c, "model": model,
            "designs_evaluated": len(grid)}


def design_cascade(params: dict, loop: str, dt: float = 1e-3, pm_min: float = PM_MIN, gm_min: float = GM_MIN) -> dict:
    """Largest-bandwidth P-PI cascade meeting the margins in both loops (:func:`cascade_margins`).

    Velocity loop: Kp_v = omega_v (J1 + J2) / N (crossover omega_v on the
    rigid inertia), PI zero at omega_v / 4; omega_v scanned up to a tenth of
    the Nyquist frequency, pi / (10 dt), as in :func:`design` (the two-mass
    model leaves out the pinion and worm modes at 7000-19000 rad/s).
    Position loop: Kv scanned up to omega_v / 2.  Both loops must be stable
    with PM >= ``pm_min`` and GM >= ``gm_min``; among those the design with the
    largest position-loop bandwidth is returned, with both loops' margins.
    """
    model = two_mass_model(params)
    best, evaluated = None, 0

    def meets(m):
        return m["phase_margin_deg"] >= pm_min and m["gain_margin_dB"] >= gm_min

    for omega_v in np.logspace(1, math.log10(0.1 * math.pi / dt), 12):
        kp_v = omega_v * (model.J1 + model.J2) / model.N
        trial = CascadeGains(kv=1.0, kp_v=float(kp_v), ki_v=float(kp_v * omega_v / 4))
        m_in, _ = cascade_margins(model, trial, dt, loop, check_stability=False)
        evaluated += 1
        if not meets(m_in):
            continue
        for kv in np.logspace(0, math.log10(omega_v / 2), 12):
            gains = CascadeGains(kv=float(kv), kp_v=trial.kp_v, ki_v=trial.ki_v)
            _, m_out = cascade_margins(model, gains, dt, loop, check_stability=False)
            evaluated += 1
            if meets(m_out) and (best is None or m_out["bandwidth_rad_s"] > best[2]["bandwidth_rad_s"]):
                m_in_s, m_out_s = cascade_margins(model, gains, dt, loop)
                if m_in_s["stable"] and m_out_s["stable"]:
                    best = (gains, m_in_s, m_out_s)
    if best is None:
        raise ValueError("no cascade of the family meets the margins")
    gains, m_in, m_out = best
    return {"gains": gains, "velocity_margins": m_in, "margins": m_out, "model": model,
            "designs_evaluated": evaluated}
