"""Linearised stiffness of the drive: the stiffness matrix, its modes and static condensations.

``k`` is a :class:`~.constants.DriveConstants`.  The step rule
(:func:`.integrator.automatic_step`) takes the highest natural frequency of
:func:`stiffness_matrix`; the harness's two-mass design model
(:func:`two_mass_parameters`) and the preload study's elastic reference
(:func:`table_stiffness`) condense it onto the table.  Pure standard library.
"""
from __future__ import annotations

import math

from .layout import TABLE
from .linalg import solve, symmetric_eigenvalues


def stiffness_matrix(k) -> list[list[float]]:
    """Linearised stiffness matrix [SI] with every contact engaged and every friction stuck.

    Gear meshes use k_m + |k_n| (the stiffest point of the mesh cycle).
    """
    lay = k.layout
    n = lay.n_coords
    kmat = [[0.0] * n for _ in range(n)]

    def add(stiffness, vec):
        for i, gi in vec.items():
            for j, gj in vec.items():
                kmat[i][j] += stiffness * gi * gj

    if k.table_friction:
        add(k.k_t, {TABLE: 1.0})
    for chain in lay.chains:
        add(k.k_m + abs(k.k_n), {chain.pinion: k.r1, TABLE: -k.r2})
        if not k.rigid:
            add(k.k_w, {chain.phi: k.a, chain.z: 1.0, chain.pinion: -k.r_wh})
            add(k.k_ax, {chain.z: 1.0})
            if k.worm_friction:
                add(k.k_s, {chain.phi: k.rc, chain.z: -k.sl, chain.pinion: k.sl * k.r_wh})
    if k.k_p:
        add(k.k_p, {lay.chain(0).z: 1.0, lay.chain(1).z: -1.0})
    return kmat


def natural_frequencies(k) -> list[float]:
    """Undamped natural frequencies [rad/s] of :func:`stiffness_matrix`, ascending."""
    kmat = stiffness_matrix(k)
    s = [1.0 / math.sqrt(m) for m in k.masses]
    n = len(s)
    a = [[kmat[i][j] * s[i] * s[j] for j in range(n)] for i in range(n)]
    return [math.sqrt(max(lam, 0.0)) for lam in symmetric_eigenvalues(a)]


def table_stiffness(k, held=()) -> float:
    """Static stiffness at the table [N.m/rad] of :func:`stiffness_matrix` with the coordinates ``held`` fixed.

    Static condensation: a unit table torque with every other free
    coordinate unloaded; the stiffness is 1 / (table angle).
    """
    kmat = stiffness_matrix(k)
    free = [i for i in range(len(kmat)) if i not in held]
    kff = [[kmat[i][j] for j in free] for i in free]
    load = [1.0 if i == TABLE else 0.0 for i in free]
    return 1.0 / solve(kff, load)[free.index(TABLE)]


def motor_coordinates(k) -> list[int]:
    """Coordinates of the motor angles (none for a rigid worm stage)."""
    return [] if k.rigid else [chain.phi for chain in k.layout.chains]


def two_mass_parameters(k, damping_ratio: float) -> dict:
    """Two-mass drive model referred to the table, for controller design.

    * motor side: J1 = n_chains J_m N^2 with the total ratio N = i_w r2 / r1 [kg.m2];
    * load side: J2 = I_t + n_chains I_p (r2/r1)^2 [kg.m2] (small gears and
      wheels move with the table through the stiff gear mesh);
    * K: :func:`table_stiffness` with the motors held [N.m/rad] (pass the
      constants of a friction-free configuration: the friction elements
      slide, so their stick springs carry nothing);
    * c = 2 zeta sqrt(K J1 J2 / (J1 + J2)) [N.m.s/rad] from ``damping_ratio``.

    Returns ``{"J1", "J2", "K", "c", "N"}``.
    """
    K = table_stiffness(k, held=motor_coordinates(k))
    N = k.i_w * k.rho
    # a rigid worm stage carries the reflected motor inertia in I_p: give it back to the motor side
    pinion = k.I_p - (k.J_m * k.i_w ** 2 if k.rigid else 0.0)
    J1 = k.n_chains * k.J_m * N ** 2
    J2 = k.I_t + k.n_chains * pinion * k.rho ** 2
    c = 2 * damping_ratio * math.sqrt(K * J1 * J2 / (J1 + J2))
    return {"J1": J1, "J2": J2, "K": K, "c": c, "N": N}
