"""The preloaded assembly state of the double worm drive (drive.mode 1, compliant worms).

The nuts are tightened with both worm shafts held (phi_A = phi_B = 0), no
input torques and a free table.  :func:`assemble` solves the static
equilibrium for (z_A, theta_1, theta_2, theta_3, z_B) and the worm friction
forces that hold the worms, with mesh A on its +1 flank and mesh B on -1.
If the preload is too weak to close the gaps against the axial supports,
the drive assembles with both gear meshes open (:func:`assemble_open`).
``k`` is a :class:`~.constants.DriveConstants`.  Pure standard library.
"""
from __future__ import annotations

from .elements import mesh_phase, ste
from .equations import derivatives
from .layout import TABLE, position
from .linalg import solve

#: Preload forces below this [N] start the drive undeformed instead of solving the assembly.
MIN_ASSEMBLY_FORCE = 1e-6

_NO_INPUTS = (0.0, 0.0, 0.0)
_NO_SLIP = (0.0, 0.0, 0.0)


def needs_assembly(k) -> bool:
    """True when the preload deflects the drive measurably.

    Below a micronewton the preload deflects nothing measurable (and the
    Newton steps, scaled to the deflections, would underflow): the drive then
    starts undeformed.
    """
    return k.F0 > MIN_ASSEMBLY_FORCE


def assemble(k) -> tuple[list, list]:
    """State and slip positions of the preloaded assembly equilibrium; returns ``(x, slip)``.

    The friction elements start with the strain that carries the holding
    forces, clipped to mu_s N where the worm cannot self-lock.
    """
    lay = k.layout
    ia, ib = lay.chain(0), lay.chain(1)
    unknown_q = [ia.z, ia.pinion, TABLE, ib.pinion, ib.z]
    d_g = k.F0 * k.r_wh / (k.r1 * k.k_m)
    d_w = k.F0 / k.k_w

    # contact-side initial guess
    q = [0.0] * lay.n_coords
    for _ in range(3):
        for chain, s in ((ia, 1.0), (ib, -1.0)):
            eps, _ = ste(k, mesh_phase(k, q[chain.pinion], q[TABLE])) if k.ste_harmonics else (0.0, 0.0)
            q[chain.pinion] = (k.r2 * q[TABLE] + eps + s * (k.b + d_g)) / k.r1
            q[chain.z] = s * (k.b_w + d_w) + k.r_wh * q[chain.pinion]
    y = [q[i] for i in unknown_q] + [-k.F0 * k.a / k.rc, k.F0 * k.a / k.rc]

    def state_of(yv):
        qq = list(q)
        for j, i in enumerate(unknown_q):
            qq[i] = yv[j]
        xx = [0.0] * lay.n_states
        for j in range(lay.n_coords):
            xx[position(j)] = qq[j]
        return xx

    def residual(yv):
        xx = state_of(yv)
        d = derivatives(k, xx, _NO_SLIP, _NO_INPUTS, friction_override=(yv[5], yv[6], 0.0))
        return [k.masses[j] * d[2 * j + 1] for j in range(lay.n_coords)]

    # finite-difference steps well inside the contact: the forces are piecewise linear and a
    # step larger than the expected deflection would cross into the backlash gap
    dz = 1e-3 * min(d_w, d_g)
    steps = [dz, dz / k.r1, dz / k.r1, dz / k.r1, dz] + [1e-6 * k.F0] * 2
    out: dict = {}
    try:
        for _ in range(20):
            r0 = residual(y)
            jac = [[0.0] * 7 for _ in range(7)]
            for j in range(7):
                yj = list(y)
                yj[j] += steps[j]
                rj = residual(yj)
                for i in range(7):
                    jac[i][j] = (rj[i] - r0[i]) / steps[j]
            dy = solve(jac, [-v for v in r0])
            y = [a + b for a, b in zip(y, dy)]
            if all(abs(d) <= 1e-13 + 1e-12 * abs(v) for d, v in zip(dy[:5], y[:5])):
                break
        derivatives(k, state_of(y), _NO_SLIP, _NO_INPUTS, friction_override=(y[5], y[6], 0.0), out=out)
        preloaded = (out["meshA.contact"], out["meshB.contact"]) == (1, -1)
    except ValueError:
        preloaded = False
    if not preloaded:
        return assemble_open(k)
    xx = state_of(y)
    slip = [xx[position(TABLE)], 0.0, 0.0]
    for c, chain in enumerate((ia, ib)):
        phi, z, thp = xx[position(chain.phi)], xx[position(chain.z)], xx[position(chain.pinion)]
        xs = k.rc * phi - k.sl * (z - k.r_wh * thp)
        ff = y[5 + c]
        if k.worm_friction:
            lim = k.mu_s * abs(out[f"worm{'AB'[c]}.force"]) * k.inv_normal
            ff = max(-lim, min(lim, ff))
            slip[c + 1] = xs - ff / k.k_s
        else:
            slip[c + 1] = xs
    return xx, slip


def assemble_open(k) -> tuple[list, list]:
    """Assembly state when the preload cannot close the gaps of the force path; returns ``(x, slip)``.

    The spring pushes the worms apart against their axial supports only,
    z_A = -z_B = F_0 / (k_ax + 2 k_p), and each wheel/small gear rests where
    neither its worm mesh nor its gear mesh carries force: inside both
    gaps, at the middle of their overlap (table at 0).  If the two gaps do not
    overlap (a worm mesh without backlash and an STE larger than the gear
    mesh's gap, as with the ``paper`` preset's 1.54 mm), no force-free state
    exists: the wheel then starts midway between the two contact limits, with
    both meshes deflected by the same small amount, and settles in the first
    steps.
    """
    lay = k.layout
    chains = (lay.chain(0), lay.chain(1))
    zc = k.F0 / (k.k_ax + 2.0 * k.k_p)
    x = [0.0] * lay.n_states
    for chain, sgn in zip(chains, (1.0, -1.0)):
        z = sgn * zc
        theta = 0.0
        for _ in range(3):  # the STE depends weakly on the angle through the mesh phase
            eps, _ = ste(k, mesh_phase(k, theta, 0.0)) if k.ste_harmonics else (0.0, 0.0)
            lo = max((eps - k.b) / k.r1, (z - k.b_w) / k.r_wh)
            hi = min((eps + k.b) / k.r1, (z + k.b_w) / k.r_wh)
            theta = 0.5 * (lo + hi)
        x[position(chain.z)] = z
        x[position(chain.pinion)] = theta
    slip = [0.0] + [k.rc * x[position(ch.phi)] - k.sl * (x[position(ch.z)] - k.r_wh * x[position(ch.pinion)])
                    for ch in chains]
    return x, slip
