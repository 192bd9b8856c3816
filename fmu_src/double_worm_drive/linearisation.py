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


def _element_vectors(k, stuck: bool) -> list[tuple[float, float, dict]]:
    """Every linear element as (stiffness [SI], damping [SI], coordinate weights): its strain is sum(w q).

    With ``stuck`` the friction elements hold (their stick springs and dampers act);
    without, they slide and carry a force that does not change with the state
    (Coulomb), so they add neither stiffness nor damping.  Gear meshes use
    k_m + |k_n| (the stiffest point of the mesh cycle).
    """
    lay = k.layout
    elements = []
    if k.table_friction and stuck:
        elements.append((k.k_t, k.c_t, {TABLE: 1.0}))
    elements.append((0.0, k.c_tv, {TABLE: 1.0}))
    for chain in lay.chains:
        elements.append((k.k_m + abs(k.k_n), k.c_mesh, {chain.pinion: k.r1, TABLE: -k.r2}))
        if not k.rigid:
            elements.append((k.k_w, k.c_w, {chain.phi: k.a, chain.z: 1.0, chain.pinion: -k.r_wh}))
            elements.append((k.k_ax, k.c_ax, {chain.z: 1.0}))
            elements.append((0.0, k.c_motor, {chain.phi: 1.0}))
            if k.worm_friction and stuck:
                elements.append((k.k_s, k.c_s, {chain.phi: k.rc, chain.z: -k.sl, chain.pinion: k.sl * k.r_wh}))
        else:
            elements.append((0.0, k.c_motor * k.i_w ** 2, {chain.pinion: 1.0}))
    if k.k_p:
        elements.append((k.k_p, 0.0, {lay.chain(0).z: 1.0, lay.chain(1).z: -1.0}))
    return elements


def _assembled(k, column: int, stuck: bool) -> list[list[float]]:
    n = k.layout.n_coords
    mat = [[0.0] * n for _ in range(n)]
    for element in _element_vectors(k, stuck):
        coefficient, vec = element[column], element[2]
        if coefficient:
            for i, gi in vec.items():
                for j, gj in vec.items():
                    mat[i][j] += coefficient * gi * gj
    return mat


def stiffness_matrix(k, stuck: bool = True) -> list[list[float]]:
    """Linearised stiffness matrix [SI] with every contact engaged, every friction stuck (or sliding).

    Gear meshes use k_m + |k_n| (the stiffest point of the mesh cycle).
    """
    return _assembled(k, 0, stuck)


def damping_matrix(k, stuck: bool = True) -> list[list[float]]:
    """Linearised damping matrix [SI] of the same elements as :func:`stiffness_matrix`.

    The contact dampers act only in contact, and every contact is engaged here;
    the motor and table viscous losses always act; the stick dampers only when ``stuck``.
    """
    return _assembled(k, 1, stuck)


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
