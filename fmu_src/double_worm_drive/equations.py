"""Equations of motion of the drive, the friction return mapping, the energy and the output quantities.

Chain A:  motor A + worm A (phi_A, z_A) -> worm wheel A + small gear A (theta_1) -> large gear + table (theta_2)
Chain B:  motor B + worm B (phi_B, z_B) -> worm wheel B + small gear B (theta_3) -> the same table

All angles are measured in the sense that drives the table positive, so
both motors turn positive when the table does (docs/model.md, "Sign
conventions").  The state layout is :mod:`.layout`'s; ``k`` is a
:class:`~.constants.DriveConstants`, ``slip`` the slip positions of the
friction elements (table, worm A, worm B), which are not ODE states (see
:mod:`.friction`).  Every function here is pure: it returns new values and
changes none of its arguments.  The C kernel follows these functions line
for line.  No numpy: the FMU runtime imports only the standard library.
"""
from __future__ import annotations

from .elements import (contact, gear_mesh, table_friction, table_friction_limit, worm_friction,
                       worm_friction_limit, worm_mesh)
from .friction import return_map
from .layout import TABLE, position


def preload_force(k, x) -> float:
    """Axial preload spring force F_p = F_0 - k_p (z_A - z_B) [N], pushing z_A positive and z_B negative."""
    if k.k_p or k.F0:
        lay = k.layout
        return k.F0 - k.k_p * (x[position(lay.chain(0).z)] - x[position(lay.chain(1).z)])
    return 0.0


def derivatives(k, x, slip, inputs, friction_override=None, out=None):
    """Time derivative of the state ``x`` with the slip positions ``slip`` held.

    ``inputs``: (motor A torque, motor B torque, table load torque) [N.m].
    ``friction_override`` (worm friction force per chain [N], table torque
    [N.m]) replaces the friction elements, for the static assembly solve.
    ``out``, if a dict, receives the named forces (FMI output names).
    """
    TA, TB, TL = inputs
    th2, w2 = x[0], x[1]
    dx = [0.0] * len(x)
    dx[0] = w2
    # table bearing friction
    if friction_override is not None:
        T_fric = friction_override[-1]
    else:
        T_fric = table_friction(k, th2, w2, slip[0])
    Q2 = TL - T_fric
    Fp = preload_force(k, x)
    chain_size = 1 if k.rigid else 3
    for c in range(k.n_chains):
        base = 2 + 2 * c * chain_size
        Tm = TA if c == 0 else TB
        if k.rigid:
            thp, wp = x[base], x[base + 1]
            Qp = k.i_w * Tm - k.c_motor * k.i_w ** 2 * wp
            ip = base
        else:
            phi, wphi, z, wz, thp, wp = x[base:base + 6]
            dw, Pw, cw, xs, vs = worm_mesh(k, phi, wphi, z, wz, thp, wp)
            # worm friction along the thread
            if friction_override is not None:
                Ff = friction_override[c]
            elif k.worm_friction:
                Ff = worm_friction(k, Pw, xs, vs, slip[c + 1])
            else:
                Ff = 0.0
            Qphi = Tm - Pw * k.a - Ff * k.rc - k.c_motor * wphi
            Qz = -Pw + Ff * k.sl - k.k_ax * z - k.c_ax * wz + (Fp if c == 0 else -Fp)
            Qp = Pw * k.r_wh - Ff * k.sl * k.r_wh
            dx[base] = wphi
            dx[base + 1] = Qphi / k.J_m
            dx[base + 2] = wz
            dx[base + 3] = Qz / k.m_w
            ip = base + 4
            if out is not None:
                m = "AB"[c]
                out[f"worm{m}.force"] = Pw
                out[f"worm{m}.frictionForce"] = Ff
                out[f"worm{m}.contact"] = cw
                out[f"worm{m}.deflection"] = dw
        # gear mesh c (paper eqs. 1-3)
        load_p, load_2, P, f, state, K, psi, delta = gear_mesh(k, thp, wp, th2, w2)
        Qp -= load_p
        Q2 -= load_2
        dx[ip] = wp
        dx[ip + 1] = Qp / k.I_p
        if out is not None:
            m = "AB"[c]
            out[f"mesh{m}.force"] = P
            out[f"mesh{m}.te"] = delta
            out[f"mesh{m}.contact"] = state
            out[f"mesh{m}.stiffness"] = K
            out[f"mesh{m}.phase"] = psi
            out[f"mesh{m}.elasticDeflection"] = f
    dx[1] = Q2 / k.I_t
    if out is not None:
        out["preload.force"] = Fp
        out["table.frictionTorque"] = T_fric
    return dx


def update_slip(k, x, slip) -> list:
    """Slip positions after the plastic correction of every friction element at the accepted state ``x``."""
    slip = list(slip)
    if k.table_friction:
        e = return_map(x[0] - slip[0], k.k_t, table_friction_limit(k, x[1]))
        slip[0] = x[0] - e
    if k.worm_friction:
        for c in range(k.n_chains):
            base = 2 + 6 * c
            _, Pw, _, xs, vs = worm_mesh(k, *x[base:base + 6])
            e = return_map(xs - slip[c + 1], k.k_s, worm_friction_limit(k, Pw, vs))
            slip[c + 1] = xs - e
    return slip


def input_work(k, x0, x1, inputs) -> float:
    """Work [J] of the held input torques (motor A, motor B, table load [N.m]) from state x0 to x1.

    Each torque times the travel of the coordinate it acts on: the worm
    shaft phi, or with rigid worm stages the small gear through i_w, and the table.
    """
    TA, TB, TL = inputs
    w = TL * (x1[0] - x0[0])
    chain_size = 1 if k.rigid else 3
    for c in range(k.n_chains):
        base = 2 + 2 * c * chain_size
        Tm = TA if c == 0 else TB
        if k.rigid:
            w += k.i_w * Tm * (x1[base] - x0[base])
        else:
            w += Tm * (x1[base] - x0[base])
    return w


def energy(k, x, slip) -> float:
    """Kinetic plus elastic energy [J] (preload spring relative to its assembly length)."""
    e = 0.5 * sum(m * x[2 * i + 1] ** 2 for i, m in enumerate(k.masses))
    out: dict = {}
    derivatives(k, x, slip, (0.0, 0.0, 0.0), out=out)
    for c in range(k.n_chains):
        m = "AB"[c]
        e += 0.5 * out[f"mesh{m}.stiffness"] * out[f"mesh{m}.elasticDeflection"] ** 2
        if not k.rigid:
            base = 2 + 6 * c
            dw, _, _, xs, _ = worm_mesh(k, *x[base:base + 6])
            _, fw, _ = contact(dw, 0.0, k.k_w, 0.0, k.b_w, False)
            e += 0.5 * k.k_w * fw ** 2 + 0.5 * k.k_ax * x[base + 2] ** 2
            if k.worm_friction:
                e += 0.5 * k.k_s * (xs - slip[c + 1]) ** 2
    if k.k_p or k.F0:
        lay = k.layout
        d = x[position(lay.chain(0).z)] - x[position(lay.chain(1).z)]
        e += -k.F0 * d + 0.5 * k.k_p * d * d
    if k.table_friction:
        e += 0.5 * k.k_t * (x[position(TABLE)] - slip[0]) ** 2
    return e


def outputs(k, x, slip, inputs) -> dict:
    """Named outputs (FMI output names, SI units) at the state ``x``."""
    out: dict = {}
    derivatives(k, x, slip, inputs, out=out)
    th2 = x[0]
    out["table.angle"] = th2
    out["table.speed"] = x[1]
    lay = k.layout
    for c, m in enumerate("AB"):
        if c < k.n_chains:
            chain = lay.chain(c)
            if k.rigid:
                angle, speed = k.i_w * x[2 * chain.pinion], k.i_w * x[2 * chain.pinion + 1]
            else:
                angle, speed = x[2 * chain.phi], x[2 * chain.phi + 1]
        else:
            angle = speed = 0.0
            for key in ("force", "te", "contact", "stiffness", "phase", "elasticDeflection"):
                out[f"mesh{m}.{key}"] = 0
        out[f"motor{m}.angle"] = angle
        out[f"motor{m}.speed"] = speed
        for key in ("force", "frictionForce", "contact", "deflection"):
            out.setdefault(f"worm{m}.{key}", 0)
    out["drive.te"] = th2 - out["motorA.angle"] / (k.i_w * k.rho)
    out["system.energy"] = energy(k, x, slip)
    return out
