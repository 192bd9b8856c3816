"""Closed-form statics of the mechanical preload: the gear-mesh preload per assembly force and the minimum preload.

``k`` is a :class:`~.constants.DriveConstants` of a drive.mode 1
configuration; ``preload_stiffness`` and ``backlash`` are the FMI
parameters ``preload.stiffness`` [N/m] and ``mesh.backlash`` [m].  Pure
standard library.
"""
from __future__ import annotations


def minimum_preload(k, preload_stiffness: float, max_load: float) -> dict:
    """Smallest assembly force F_0 [N] whose preload holds a table load of ``max_load`` [N.m].

    Symmetric chains with the worm shafts held: each worm is pushed by the
    spring (F_0 - 2 k_p z) against its axial support k_ax z and its mesh path
    k_path = 1 / (1/k_w + (r_wh/r1)^2 / k_m) (worm mesh in series with the gear
    mesh referred to the worm axis).  The path carries force only beyond the
    gap travel z_gap = r_wh b / r1, so the gear-mesh preload is affine in F_0:

        P0 = gamma (F_0 - F_gap),  F_gap = (k_ax + 2 k_p) z_gap,
        gamma = (r_wh / r1) k_path / (k_ax + 2 k_p + k_path)

    (thread friction's axial component, tan^2 lambda ~ 0.3 %, neglected).  A
    table load T splits equally between the chains, so mesh B separates at
    T_sep = 2 P0 r2, giving F_0,min = F_gap + max_load / (2 gamma r2).

    Returns ``analytic_preload_N``, ``gap_closing_force_N`` and
    ``mesh_preload_per_assembly_force`` (gamma).
    """
    k_path = 1.0 / (1.0 / k.k_w + (k.r_wh / k.r1) ** 2 / k.k_m)
    k_axial = k.k_ax + 2.0 * preload_stiffness
    gamma = (k.r_wh / k.r1) * k_path / (k_axial + k_path)
    f_gap = gap_closing_force(k, preload_stiffness, k.b)
    return {"analytic_preload_N": f_gap + max_load / (2.0 * gamma * k.r2), "gap_closing_force_N": f_gap,
            "mesh_preload_per_assembly_force": gamma}


def gap_closing_force(k, preload_stiffness: float, backlash: float) -> float:
    """Assembly force F_gap [N] spent pushing the worms through a gear-mesh half-gap ``backlash`` [m].

    The worm travels z_gap = r_wh b / r1 axially before its path carries
    force, against its axial support and the spring: F_gap = (k_ax + 2 k_p) z_gap.
    """
    return (k.k_ax + 2.0 * preload_stiffness) * k.r_wh * backlash / k.r1


def assembly_force_for_gap(k, preload_stiffness: float, backlash: float, reference_force: float,
                           reference_backlash: float) -> float:
    """Assembly force F_0 [N] that gives a half-gap ``backlash`` [m] the gear-mesh preload of a reference drive.

    The reference is assembled with ``reference_force`` [N] at
    ``reference_backlash`` [m].  P0 = gamma (F_0 - F_gap(b)) with gamma
    independent of b, so equal preloads need F_0 - F_gap(b) equal: the fitter
    tightens the nuts further by the force that closes the extra gap.
    """
    return reference_force + (gap_closing_force(k, preload_stiffness, backlash)
                              - gap_closing_force(k, preload_stiffness, reference_backlash))


def separation_load(k, mesh_preload: float) -> float:
    """Table load [N.m] at which a gear mesh preloaded with ``mesh_preload`` [N] separates: 2 |P0| r2."""
    return 2.0 * abs(mesh_preload) * k.r2
