"""The drive's inverse model: motor torques that move the table at a set speed and acceleration.

Quasi-static, per chain, from the same elements as the plant (docs/model.md):

* table side: T_table = J_load alpha + T_bearing(omega), with the bearing's
  Stribeck limit (``friction.stribeck_limit``) faded linearly through zero speed
  over its Stribeck speed, plus its viscous part;
* each chain carries a worm-mesh force P_c [N]; the chains share the table torque
  equally while both stay on their flanks, P_A = +P0 + F, P_B = -P0 + F with
  F = T_table / (n N a), P0 the preload's worm-mesh force; a chain that would
  cross zero leaves its flank and the other carries 2 F alone;
* the motor torque of a chain in steady sliding is the worm's inclined plane with
  friction, T_c = J_m N alpha + c_m N omega + a P_c + s(v_s) mu(v_s) r_w |P_c| / cos(alpha_n),
  where a = r_wh / i_w is the lead per radian, v_s = r_w cos(lambda) N omega the
  sliding speed, mu(v_s) the Stribeck law of the worm mesh and s(v_s) the sign of
  v_s faded linearly over the worm's Stribeck velocity.

The thread friction's component on the wheel, sin(lambda) times the friction force
(0.3 % of P_c for the default worm), is left out of the table balance: the speed
loop's integrator carries it.

The last line carries the worm efficiencies by power-flow direction: driving a
load (P_c and omega of one sign) costs a P_c (1 + mu' / tan(lambda)) = a P_c / eta_WG
(about 2.2 times the ideal torque for the default self-locking worm), and braking
through a self-locking worm (P_c against omega) needs a torque in the direction of
motion, |P_c| r_w (mu' - tan(lambda)) > 0.  J alpha alone would get both wrong.
Nothing here is tuned: every constant is the plant's (:func:`for_plant`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

from ..friction import stribeck_limit
from .schema import setting, units


@dataclass(frozen=True)
class FeedForward:
    """Constants of the inverse model (SI; angles and speeds of the table unless named for the motor)."""

    n_chains: int = setting(1, '1', 'worm chains driving the table (1 or 2)')
    total_ratio: float = setting(240.0, '1', 'N, motor angle per table angle')
    motor_inertia: float = setting(0.0, 'kg.m2', 'J_m, motor + worm of one chain')
    motor_damping: float = setting(0.0, 'N.m.s/rad', "c_m, viscous loss of one chain's motor and worm")
    load_inertia: float = setting(0.0, 'kg.m2', 'J_load, table plus the small gears and wheels referred to the table')
    bearing_coulomb: float = setting(0.0, 'N.m', 'table bearing Coulomb torque')
    bearing_static: float = setting(0.0, 'N.m', 'table bearing breakaway torque')
    bearing_stribeck: float = setting(1e-3, 'rad/s', 'table bearing Stribeck speed')
    bearing_viscous: float = setting(0.0, 'N.m.s/rad', 'table bearing viscous friction')
    lead: float = setting(0.0015, 'm/rad', 'a = r_wh / i_w, worm lead per radian')
    pitch_radius: float = setting(0.0286, 'm', 'r_w, worm pitch radius')
    sliding_ratio: float = setting(0.0286, 'm/rad', 'r_w cos(lambda): sliding speed per worm speed')
    friction: float = setting(0.0, '1', 'mu / cos(alpha_n), sliding')
    static_friction: float = setting(0.0, '1', 'mu_s / cos(alpha_n), at rest')
    stribeck_velocity: float = setting(0.01, 'm/s', 'worm Stribeck sliding velocity')
    preload_force: float = setting(0.0, 'N', 'P0, worm-mesh force of chain A at rest from the preload (B carries -P0)')

    def scaled(self, gain: float) -> "FeedForward":
        """The same drive with every torque term scaled by ``gain`` (0 switches the feed-forward off)."""
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        for name in ("motor_inertia", "motor_damping", "load_inertia", "bearing_coulomb", "bearing_static",
                     "bearing_viscous", "friction", "static_friction"):
            values[name] = values[name] * gain
        return FeedForward(**values)


#: Unit of every constant of :class:`FeedForward` (for reports).
FEEDFORWARD_UNITS = units(FeedForward)


def faded_sign(v: float, v_fade: float) -> float:
    """sign(v) faded linearly to 0 inside |v| < v_fade [1]."""
    r = v / v_fade
    if r > 1.0:
        return 1.0
    if r < -1.0:
        return -1.0
    return r


def table_torque(ff: FeedForward, speed: float, accel: float) -> float:
    """Torque [N.m] the chains must put on the table: inertia, bearing friction (faded through 0), viscous."""
    bearing = stribeck_limit(speed, 1.0, ff.bearing_coulomb, ff.bearing_static, ff.bearing_stribeck)
    return ff.load_inertia * accel + faded_sign(speed, ff.bearing_stribeck) * bearing + ff.bearing_viscous * speed


def mesh_forces(ff: FeedForward, torque: float) -> tuple[float, float]:
    """Worm-mesh forces (P_A, P_B) [N] that put ``torque`` [N.m] on the table with the preload kept."""
    share = torque / (ff.n_chains * ff.total_ratio * ff.lead)
    if ff.n_chains == 1:
        return share, 0.0
    p_a = ff.preload_force + share
    p_b = share - ff.preload_force
    if p_b > 0.0:       # chain B lifts off its flank: A carries the whole torque
        return share + share, 0.0
    if p_a < 0.0:       # chain A lifts off
        return 0.0, share + share
    return p_a, p_b


def chain_torque(ff: FeedForward, force: float, speed: float, accel: float) -> float:
    """Motor torque [N.m] of one chain carrying worm-mesh force ``force`` [N] at table ``speed``, ``accel``."""
    n = ff.total_ratio
    v_s = ff.sliding_ratio * n * speed
    mu = stribeck_limit(v_s, 1.0, ff.friction, ff.static_friction, ff.stribeck_velocity)
    thread = faded_sign(v_s, ff.stribeck_velocity) * mu * ff.pitch_radius * abs(force)
    return ff.motor_inertia * n * accel + ff.motor_damping * n * speed + ff.lead * force + thread


def motor_torques(ff: FeedForward, speed: float, accel: float) -> tuple[float, float]:
    """Feed-forward torques (T_A, T_B) [N.m] for table ``speed`` [rad/s] and ``accel`` [rad/s^2].

    For one chain T_B is 0.  At rest both are the preload's holding torques +-a P0.
    """
    p_a, p_b = mesh_forces(ff, table_torque(ff, speed, accel))
    t_a = chain_torque(ff, p_a, speed, accel)
    if ff.n_chains == 1:
        return t_a, 0.0
    return t_a, chain_torque(ff, p_b, speed, accel)


def for_plant(k, preload_force: float) -> FeedForward:
    """The inverse model of the drive with constants ``k`` (:class:`~..constants.DriveConstants`).

    ``preload_force`` [N]: chain A's worm-mesh force in the assembled drive at rest
    (the plant's ``wormA.force`` output after assembly; 0 for one chain).
    """
    if k.rigid:
        raise ValueError("the feed-forward needs the worm stage (worm.rigid = false)")
    n = k.i_w * k.rho
    pinion = k.I_p
    ca = math.cos(k.alpha_n)
    return FeedForward(
        n_chains=k.n_chains, total_ratio=n, motor_inertia=k.J_m, motor_damping=k.c_motor,
        load_inertia=k.I_t + k.n_chains * pinion * k.rho ** 2,
        bearing_coulomb=k.T_c if k.table_friction else 0.0, bearing_static=k.T_s if k.table_friction else 0.0,
        bearing_stribeck=k.w_st, bearing_viscous=k.c_tv, lead=k.a, pitch_radius=k.r_w, sliding_ratio=k.rc,
        friction=k.mu / ca if k.worm_friction else 0.0, static_friction=k.mu_s / ca if k.worm_friction else 0.0,
        stribeck_velocity=k.v_st, preload_force=preload_force if k.n_chains == 2 else 0.0)
