"""The coefficients the equations of motion use, derived once from the validated parameters.

:func:`drive_constants` turns the FMI parameters (:mod:`.parameters`) and the
preset's quantities (:mod:`.presets`) into :class:`DriveConstants`: radii,
stiffnesses, damping coefficients from their damping ratios, worm
kinematics and the switches of every element.  The symbols follow
docs/model.md; the C kernel's ``drive_constants`` struct has the same fields
in the same order.  Pure standard library.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .elements import worm_lead, worm_pitch_radius
from .layout import StateLayout
from .presets import PRESETS


@dataclass(frozen=True)
class DriveConstants:
    """Derived coefficients of one drive configuration (SI units)."""

    mode: int                #: 1 double worm drive, 0 single-worm baseline
    rigid: bool              #: rigid lossless worm stage (no worm DOFs)
    n_chains: int            #: 2 in mode 1, else 1
    # gear stage
    r1: float                #: small-gear radius along the line of action [m]
    r2: float                #: large-gear (table) radius along the line of action [m]
    rho: float               #: r2 / r1 [1]
    z1: int                  #: small-gear teeth (mesh phase per mesh angle) [1]
    k_m: float               #: mean mesh stiffness [N/m]
    k_n: float               #: mesh stiffness fluctuation amplitude [N/m]
    ste_harmonics: tuple     #: (order n, amplitude [m], phase [rad]) of each non-zero STE harmonic
    phi_k: float             #: phase of the stiffness fluctuation [rad]
    b: float                 #: gear-mesh half-gap [m]
    damping_in_gap: bool     #: the paper's damping inside the gap
    energy_consistent: bool  #: forces from the position dependence of K and the STE
    # worm stage
    i_w: float               #: worm ratio [1]
    r_wh: float              #: worm-wheel pitch radius [m]
    lam: float               #: lead angle [rad]
    alpha_n: float           #: normal pressure angle [rad]
    a: float                 #: worm lead per radian, r_wh / i_w [m/rad]
    r_w: float               #: worm pitch radius [m]
    rc: float                #: d(sliding velocity)/d(worm speed), r_w cos(lam) [m/rad]
    sl: float                #: sin(lam) [1]
    inv_normal: float        #: normal force per worm mesh force, 1 / (cos a_n cos lam) [1]
    mu: float                #: worm sliding friction coefficient [1]
    mu_s: float              #: worm static friction coefficient [1]
    v_st: float              #: worm Stribeck velocity [m/s]
    k_s: float               #: worm stick stiffness along the thread [N/m]
    k_w: float               #: worm mesh stiffness [N/m]
    b_w: float               #: worm mesh half-gap [m]
    k_ax: float              #: worm axial support stiffness [N/m]
    m_w: float               #: worm axial mass [kg]
    J_m: float               #: motor + worm inertia [kg.m2]
    c_motor: float           #: motor viscous damping [N.m.s/rad]
    F0: float                #: preload assembly force (0 without preload) [N]
    k_p: float               #: preload spring stiffness (0 without preload) [N/m]
    worm_friction: bool      #: worm friction elements present
    # table
    I_t: float               #: table + large gear inertia [kg.m2]
    T_c: float               #: table Coulomb torque [N.m]
    T_s: float               #: table breakaway torque [N.m]
    w_st: float              #: table Stribeck speed [rad/s]
    c_tv: float              #: table viscous friction [N.m.s/rad]
    k_t: float               #: table stick stiffness [N.m/rad]
    table_friction: bool     #: table friction element present
    # inertias and damping coefficients
    I_p: float               #: small gear + worm wheel inertia (+ reflected motor if rigid) [kg.m2]
    m_e: float               #: gear-mesh equivalent mass [kg]
    c_mesh: float            #: gear-mesh damping [N.s/m]
    w1: float                #: mesh-angle weight of the small gear [1]
    w2r: float               #: mesh-angle weight of the table times rho [1]
    c_w: float               #: worm mesh damping [N.s/m]
    c_ax: float              #: worm axial damping [N.s/m]
    c_s: float               #: worm stick damping [N.s/m]
    c_t: float               #: table stick damping [N.m.s/rad]
    masses: tuple            #: mass or inertia of every coordinate, in layout order [kg or kg.m2]

    @property
    def layout(self) -> StateLayout:
        """The state layout of this configuration."""
        return StateLayout(self.n_chains, self.rigid)


def drive_constants(p: dict) -> DriveConstants:
    """The :class:`DriveConstants` of a validated parameter dict ``p`` (``parameters.validate``)."""
    pre = PRESETS[p["preset"]](p)
    mode = int(p["drive.mode"])
    rigid = bool(p["worm.rigid"])
    n_chains = 2 if mode == 1 else 1

    r1 = pre["pinion_radius"]
    r2 = pre["wheel_radius"]
    rho = r2 / r1
    k_m = pre["mean_stiffness"]
    k_n = pre["stiffness_ratio"] * k_m
    ste_harmonics = tuple((n + 1, amp, p[f"mesh.ste{n + 1}.phase"])
                          for n, amp in enumerate(pre["ste_amplitudes"]) if amp != 0.0)

    i_w = p["worm.ratio"]
    r_wh = p["worm.wheelRadius"]
    lam = p["worm.leadAngle"]
    alpha_n = p["worm.normalPressureAngle"]
    a = worm_lead(r_wh, i_w)
    r_w = worm_pitch_radius(r_wh, i_w, lam)
    rc = r_w * math.cos(lam)
    sl = math.sin(lam)
    inv_normal = 1.0 / (math.cos(alpha_n) * math.cos(lam))
    mu_s = p["worm.staticFrictionCoefficient"]
    k_s = p["worm.frictionStiffness"]
    k_w = p["worm.meshStiffness"]
    k_ax = p["worm.axialStiffness"]
    m_w = p["worm.axialMass"]
    J_m = p["motor.inertia"]
    preloaded = mode == 1 and not rigid
    I_t = p["table.inertia"]
    k_t = p["table.frictionStiffness"]

    I_p = p["gear.pinionInertia"] + p["worm.wheelInertia"]
    if rigid:
        I_p += J_m * i_w ** 2
    m_e = 1.0 / (r1 ** 2 / I_p + r2 ** 2 / I_t)
    # mesh angle weights: the inertia-weighted (rigid-body) angle of the pinion/table pair
    I_t_ref = I_t / rho ** 2
    m_ew = 1.0 / (a ** 2 / J_m + 1.0 / m_w + r_wh ** 2 / I_p)
    m_s = 1.0 / (rc ** 2 / J_m + sl ** 2 / m_w + (sl * r_wh) ** 2 / I_p)
    masses = [I_t]
    for _ in range(n_chains):
        masses += [I_p] if rigid else [J_m, m_w, I_p]

    return DriveConstants(
        mode=mode, rigid=rigid, n_chains=n_chains,
        r1=r1, r2=r2, rho=rho, z1=int(p["gear.pinionTeeth"]), k_m=k_m, k_n=k_n,
        ste_harmonics=ste_harmonics, phi_k=p["mesh.stiffnessPhase"], b=p["mesh.backlash"],
        damping_in_gap=bool(p["mesh.dampingInGap"]), energy_consistent=bool(p["mesh.energyConsistent"]),
        i_w=i_w, r_wh=r_wh, lam=lam, alpha_n=alpha_n, a=a, r_w=r_w, rc=rc, sl=sl, inv_normal=inv_normal,
        mu=p["worm.frictionCoefficient"], mu_s=mu_s, v_st=p["worm.stribeckVelocity"], k_s=k_s, k_w=k_w,
        b_w=p["worm.backlash"], k_ax=k_ax, m_w=m_w, J_m=J_m, c_motor=p["motor.viscousDamping"],
        F0=p["preload.assemblyForce"] if preloaded else 0.0,
        k_p=p["preload.stiffness"] if preloaded else 0.0,
        worm_friction=mu_s > 0.0 and not rigid,
        I_t=I_t, T_c=p["table.coulombTorque"], T_s=p["table.staticTorque"], w_st=p["table.stribeckSpeed"],
        c_tv=p["table.viscousDamping"], k_t=k_t, table_friction=p["table.staticTorque"] > 0.0,
        I_p=I_p, m_e=m_e, c_mesh=2.0 * p["mesh.dampingRatio"] * math.sqrt(k_m * m_e),
        w1=I_p / (I_p + I_t_ref), w2r=(I_t_ref / (I_p + I_t_ref)) * rho,
        c_w=2.0 * p["worm.meshDampingRatio"] * math.sqrt(k_w * m_ew),
        c_ax=2.0 * p["worm.axialDampingRatio"] * math.sqrt(k_ax * m_w),
        c_s=2.0 * p["worm.frictionDampingRatio"] * math.sqrt(k_s * m_s),
        c_t=2.0 * p["table.frictionDampingRatio"] * math.sqrt(k_t * I_t),
        masses=tuple(masses),
    )
