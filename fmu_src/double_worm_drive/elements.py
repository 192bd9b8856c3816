"""The drive's force elements, one function per physical element (docs/model.md gives the derivations).

* :func:`contact`: a spring-damper with a backlash dead band (both meshes);
* :func:`gear_mesh`: the small-gear/table mesh of the paper's eqs. 1-3, with
  position-dependent stiffness K(psi) and static transmission error eps(psi),
  their harmonics from one sin/cos pair of the mesh phase (:func:`angle_multiples`);
* :func:`worm_mesh`: the worm/wheel mesh, its thread-direction coordinate and
  sliding velocity;
* :func:`worm_friction`, :func:`table_friction`: the elasto-plastic friction
  elements of :mod:`.friction` at the worm thread and the table bearing;
* worm kinematics and the inclined-plane efficiencies.

``k`` is a :class:`~.constants.DriveConstants`.  The C kernel has one
function per element with the same name and operation order.  Pure standard
library.
"""
from __future__ import annotations

import math

from .friction import friction_force, stribeck_limit


# --- worm kinematics and efficiencies ------------------------------------------
def worm_lead(wheel_radius: float, ratio: float) -> float:
    """Worm lead per radian of worm rotation, lead / 2 pi = r_wh / i_w [m/rad]."""
    return wheel_radius / ratio


def worm_pitch_radius(wheel_radius: float, ratio: float, lead_angle: float) -> float:
    """Worm pitch radius r_w = (r_wh / i_w) / tan(lambda) [m]."""
    return worm_lead(wheel_radius, ratio) / math.tan(lead_angle)


def worm_efficiencies(lead_angle: float, mu: float, normal_pressure_angle: float) -> tuple[float, float]:
    """Forward and back-drive efficiencies [1] of a worm mesh (inclined-plane formulas).

    eta_WG = (cos a_n - mu tan l) / (cos a_n + mu cot l),
    eta_GW = (cos a_n - mu cot l) / (cos a_n + mu tan l).
    """
    ca, tl = math.cos(normal_pressure_angle), math.tan(lead_angle)
    return (ca - mu * tl) / (ca + mu / tl), (ca - mu / tl) / (ca + mu * tl)


def self_locking(lead_angle: float, mu_static: float, normal_pressure_angle: float) -> bool:
    """True when tan(lambda) <= mu_s / cos(alpha_n): the worm holds a static back-driving load."""
    return math.tan(lead_angle) <= mu_static / math.cos(normal_pressure_angle)


# --- contact with backlash -------------------------------------------------------
def contact(u, ud, k, c, b, damping_in_gap):
    """Backlash contact: force [N], elastic deflection f(u) [m] and contact state (+1, 0, -1).

    u: relative displacement [m]; ud: its rate [m/s]; k [N/m], c [N.s/m];
    b: half-gap [m].  Without ``damping_in_gap`` the damper never pulls the
    flanks together (MSL ElastoBacklash).
    """
    if u > b:
        f = u - b
        force = k * f + c * ud
        if force < 0.0 and not damping_in_gap:
            force = 0.0
        return force, f, 1
    if u < -b:
        f = u + b
        force = k * f + c * ud
        if force > 0.0 and not damping_in_gap:
            force = 0.0
        return force, f, -1
    return (c * ud if damping_in_gap else 0.0), 0.0, 0


# --- gear mesh ----------------------------------------------------------------------
def mesh_phase(k, theta_p: float, theta_2: float) -> float:
    """Mesh phase psi [rad] = z1 (w1 theta_p + w2 rho theta_2)."""
    return k.z1 * (k.w1 * theta_p + k.w2r * theta_2)


def angle_multiples(psi: float, order: int) -> tuple[list, list]:
    """sin(n psi) and cos(n psi) [1] for n = 1 .. ``order`` from one libm sin/cos pair.

    Angle addition, sin((n+1) x) = sin(n x) cos x + cos(n x) sin x and
    cos((n+1) x) = cos(n x) cos x - sin(n x) sin x, replaces 2 (order - 1)
    transcendental calls per mesh evaluation.  Harmonic 1 is libm's own
    result; for n = 2, 3 the rounding error stays below 4 n ulp of 1
    whatever psi (each step adds two rounded products and a rounded sum of
    unit-bounded terms to an error it multiplies by at most 1),
    ``tests/double_worm_drive/test_elements.py`` checks (8 n + 1) ulp against libm.
    """
    s1, c1 = math.sin(psi), math.cos(psi)
    sines, cosines = [s1], [c1]
    for _ in range(order - 1):
        s, c = sines[-1], cosines[-1]
        sines.append(s * c1 + c * s1)
        cosines.append(c * c1 - s * s1)
    return sines, cosines


def phase_shifted(s: float, c: float, phase: float) -> tuple[float, float]:
    """sin(x + phase), cos(x + phase) from s = sin x, c = cos x; unchanged (exact) for phase 0."""
    if phase == 0.0:
        return s, c
    cp, sp = math.cos(phase), math.sin(phase)
    return s * cp + c * sp, c * cp - s * sp


def ste_order(k) -> int:
    """Highest harmonic order of the STE (0 without STE)."""
    return k.ste_harmonics[-1][0] if k.ste_harmonics else 0


def ste(k, psi: float, multiples=None) -> tuple[float, float]:
    """Static transmission error eps(psi) [m] and d eps / d psi [m/rad].

    eps = sum_n eps_n sin(n psi + phi_n); ``multiples`` are
    :func:`angle_multiples` of psi if the caller has them.
    """
    e = ed = 0.0
    if k.ste_harmonics:
        sines, cosines = multiples or angle_multiples(psi, ste_order(k))
        for n, amp, ph in k.ste_harmonics:
            sn, cn = phase_shifted(sines[n - 1], cosines[n - 1], ph)
            e += amp * sn
            ed += n * amp * cn
    return e, ed


def gear_mesh(k, thp, wp, th2, w2):
    """Gear mesh between a small gear (theta_p, its rate wp) and the table (theta_2, w2).

    delta = r1 theta_p - r2 theta_2, u = delta - eps(psi), P = K(psi) f(u) + c du/dt
    (paper eqs. 1-3).  Returns ``(load_p, load_2, P, f, contact_state, K, psi, delta)``:
    the generalised loads [N.m] that the mesh subtracts from the small gear's
    and the table's torque balances (with the position dependence of K and
    eps when ``energy_consistent``), the contact force P [N], the elastic
    deflection f [m], the contact state, K [N/m], psi [rad] and delta [m].
    """
    r1, r2, z1 = k.r1, k.r2, k.z1
    psi = z1 * (k.w1 * thp + k.w2r * th2)
    psid = z1 * (k.w1 * wp + k.w2r * w2)
    multiples = angle_multiples(psi, max(1, ste_order(k)))
    sin_k, cos_k = phase_shifted(multiples[0][0], multiples[1][0], k.phi_k)  # of psi + phi_k
    K = k.k_m + k.k_n * cos_k
    eps, epsp = ste(k, psi, multiples) if k.ste_harmonics else (0.0, 0.0)
    delta = r1 * thp - r2 * th2
    u = delta - eps
    ud = r1 * wp - r2 * w2 - epsp * psid
    P, f, state = contact(u, ud, K, k.c_mesh, k.b, k.damping_in_gap)
    if k.energy_consistent:
        # generalised forces of U = K(psi) f(u)^2 / 2 with u = delta - eps(psi)
        half_dK = -0.5 * k.k_n * sin_k * f * f
        load_p = P * (r1 - epsp * z1 * k.w1) + half_dK * z1 * k.w1
        load_2 = P * (-r2 - epsp * z1 * k.w2r) + half_dK * z1 * k.w2r
    else:
        load_p = P * r1
        load_2 = -(P * r2)
    return load_p, load_2, P, f, state, K, psi, delta


# --- worm mesh and friction ------------------------------------------------------
def worm_mesh(k, phi, wphi, z, wz, thp, wp):
    """Worm/wheel mesh of one chain.

    delta_w = a phi + z - r_wh theta_p, P_w = k_w f(delta_w) + c_w d(delta_w)/dt.
    Returns the deflection delta_w [m], the mesh force P_w [N], the contact
    state, the thread-direction coordinate x_s [m] and the sliding velocity
    v_s = r_w cos(lam) dphi/dt - sin(lam) (dz/dt - r_wh dtheta_p/dt) [m/s].
    """
    rwh = k.r_wh
    dw = k.a * phi + z - rwh * thp
    Pw, _, state = contact(dw, k.a * wphi + wz - rwh * wp, k.k_w, k.c_w, k.b_w, False)
    xs = k.rc * phi - k.sl * (z - rwh * thp)
    vs = k.rc * wphi - k.sl * (wz - rwh * wp)
    return dw, Pw, state, xs, vs


def worm_friction_limit(k, Pw, vs):
    """Friction limit mu(v_s) N [N] of a worm mesh, N = |P_w| / (cos a_n cos lam)."""
    return stribeck_limit(vs, abs(Pw) * k.inv_normal, k.mu, k.mu_s, k.v_st)


def worm_friction(k, Pw, xs, vs, slip):
    """Friction force [N] along the thread of a worm mesh with slip position ``slip`` [m]."""
    return friction_force(xs - slip, vs, k.k_s, k.c_s, worm_friction_limit(k, Pw, vs))


def table_friction_limit(k, w2):
    """Friction limit [N.m] of the table bearing at table speed ``w2`` [rad/s]."""
    return stribeck_limit(w2, 1.0, k.T_c, k.T_s, k.w_st)


def table_friction(k, th2, w2, slip):
    """Table bearing friction torque [N.m] (opposes positive motion when positive), viscous part included."""
    if k.table_friction:
        return friction_force(th2 - slip, w2, k.k_t, k.c_t, table_friction_limit(k, w2)) + k.c_tv * w2
    return k.c_tv * w2
