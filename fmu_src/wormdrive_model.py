"""Lumped torsional model of the double worm-gear anti-backlash drive (pure physics).

Chain A:  motor A + worm A (phi_A, z_A) -> worm wheel A + small gear A (theta_1) -> large gear + table (theta_2)
Chain B:  motor B + worm B (phi_B, z_B) -> worm wheel B + small gear B (theta_3) -> the same table

Generalised coordinates ``q`` and the state ``x = [q_0, v_0, q_1, v_1, ...]``:
table angle theta_2 first; then per chain the motor/worm angle phi [rad], the
worm's axial displacement z [m] and the small-gear angle theta_p [rad]
(a rigid worm stage keeps only theta_p).  All angles are measured in the
sense that drives the table positive, so both motors turn positive when the
table does (docs/model.md, "Sign conventions").

Forces (docs/model.md gives the derivation):

* gear mesh (paper eqs. 1-3, both meshes acting on the table):
  delta = r1 theta_p - r2 theta_2, u = delta - eps(psi), P = K(psi) f(u) + c du/dt
  with K = k_m + k_n cos(psi + phi_n), eps = sum eps_n sin(n psi + phi_n) and the
  mesh phase psi = z1 * (inertia-weighted mesh angle), which follows rotation;
* worm mesh: delta_w = (r_wh / i_w) phi + z - r_wh theta_p, P_w = k_w f(delta_w) + c_w d(delta_w)/dt;
* worm friction along the thread (sliding velocity v_s = r_w cos(lam) dphi/dt
  - sin(lam) (dz/dt - r_wh dtheta_p/dt)), limited by mu N, N = |P_w| / (cos a_n cos lam);
* axial support k_ax of each worm and the preload spring F_p = F_0 - k_p (z_A - z_B)
  pushing z_A positive and z_B negative;
* table bearing friction (Coulomb + stiction + viscous).

No numpy: the FMU runtime imports only the standard library.
"""
from __future__ import annotations

import math

from wormdrive_friction import friction_force, return_map, stribeck_limit
from wormdrive_linalg import solve, symmetric_eigenvalues
from wormdrive_params import PRESETS, validate

#: RK4 step rule constant: h <= STEP_RULE_FACTOR / omega_max.  At h omega = 0.2 the
#: classical RK4 relative frequency error (h omega)^4 / 120 is 1.3e-5 and the amplitude
#: error (h omega)^6 / 144 is 4.4e-7 per step for the stiffest mode (docs/model.md).
STEP_RULE_FACTOR = 0.2
#: Internal steps are 1 ms divided by a whole number, so common communication steps are multiples.
STEP_RULE_BASE = 1e-3
#: Preload forces below this [N] start the drive undeformed instead of solving the assembly.
MIN_ASSEMBLY_FORCE = 1e-6
#: A state component beyond this magnitude is treated as divergence.
DIVERGENCE_BOUND = 1e8


class DivergenceError(RuntimeError):
    """The state became non-finite or unbounded during integration."""


def _contact(u, ud, k, c, b, damping_in_gap):
    """Backlash contact force, elastic deflection f(u) and contact state (+1, 0, -1)."""
    if u > b:
        f = u - b
        force = k * f + c * ud
        if force < 0.0 and not damping_in_gap:
            force = 0.0  # the damper never pulls the flanks together (MSL ElastoBacklash)
        return force, f, 1
    if u < -b:
        f = u + b
        force = k * f + c * ud
        if force > 0.0 and not damping_in_gap:
            force = 0.0
        return force, f, -1
    return (c * ud if damping_in_gap else 0.0), 0.0, 0


class DriveModel:
    """The drive's equations, fixed-step RK4 integrator and derived quantities.

    Parameters
    ----------
    values : dict
        Parameter values by FMI name (see ``wormdrive_params.PARAMETERS``);
        missing names take their defaults.  Invalid values raise ``ValueError``.
    assemble : bool
        Start from the preloaded assembly equilibrium (mode 1) instead of the
        undeformed state.
    """

    def __init__(self, values: dict | None = None, assemble: bool = True):
        p = validate(values or {})
        self.params = p
        pre = PRESETS[p["preset"]](p)
        self.preset_values = pre
        self.mode = int(p["drive.mode"])
        self.rigid = bool(p["worm.rigid"])
        self.n_chains = 2 if self.mode == 1 else 1

        # --- gear stage ---
        self.r1 = pre["pinion_radius"]
        self.r2 = pre["wheel_radius"]
        self.rho = self.r2 / self.r1
        self.z1 = int(p["gear.pinionTeeth"])
        self.k_m = pre["mean_stiffness"]
        self.k_n = pre["stiffness_ratio"] * self.k_m
        self.ste_harmonics = tuple((n + 1, amp, p[f"mesh.ste{n + 1}.phase"])
                         for n, amp in enumerate(pre["ste_amplitudes"]) if amp != 0.0)
        self.phi_k = p["mesh.stiffnessPhase"]
        self.b = p["mesh.backlash"]
        self.damping_in_gap = bool(p["mesh.dampingInGap"])
        self.energy_consistent = bool(p["mesh.energyConsistent"])

        # --- worm stage ---
        self.i_w = p["worm.ratio"]
        self.r_wh = p["worm.wheelRadius"]
        self.lam = p["worm.leadAngle"]
        self.a = self.r_wh / self.i_w                       # lead / 2 pi [m/rad]
        self.r_w = self.a / math.tan(self.lam)              # worm pitch radius [m]
        self.rc = self.r_w * math.cos(self.lam)             # d v_s / d phi_dot
        self.sl = math.sin(self.lam)
        self.inv_normal = 1.0 / (math.cos(p["worm.normalPressureAngle"]) * math.cos(self.lam))
        self.mu = p["worm.frictionCoefficient"]
        self.mu_s = p["worm.staticFrictionCoefficient"]
        self.v_st = p["worm.stribeckVelocity"]
        self.k_s = p["worm.frictionStiffness"]
        self.k_w = p["worm.meshStiffness"]
        self.b_w = p["worm.backlash"]
        self.k_ax = p["worm.axialStiffness"]
        self.m_w = p["worm.axialMass"]
        self.J_m = p["motor.inertia"]
        self.c_motor = p["motor.viscousDamping"]
        self.F0 = p["preload.assemblyForce"] if (self.mode == 1 and not self.rigid) else 0.0
        self.k_p = p["preload.stiffness"] if (self.mode == 1 and not self.rigid) else 0.0
        self.worm_friction = self.mu_s > 0.0 and not self.rigid

        # --- table ---
        self.I_t = p["table.inertia"]
        self.T_c = p["table.coulombTorque"]
        self.T_s = p["table.staticTorque"]
        self.w_st = p["table.stribeckSpeed"]
        self.c_tv = p["table.viscousDamping"]
        self.k_t = p["table.frictionStiffness"]
        self.table_friction = self.T_s > 0.0

        # --- inertias and derived damping coefficients ---
        self.I_p = p["gear.pinionInertia"] + p["worm.wheelInertia"]
        if self.rigid:
            self.I_p += self.J_m * self.i_w ** 2
        self.m_e = 1.0 / (self.r1 ** 2 / self.I_p + self.r2 ** 2 / self.I_t)
        self.c_mesh = 2.0 * p["mesh.dampingRatio"] * math.sqrt(self.k_m * self.m_e)
        # Mesh angle weights: the inertia-weighted (rigid-body) angle of the pinion/table pair.
        I_t_ref = self.I_t / self.rho ** 2
        self.w1 = self.I_p / (self.I_p + I_t_ref)
        self.w2r = (I_t_ref / (self.I_p + I_t_ref)) * self.rho
        m_ew = 1.0 / (self.a ** 2 / self.J_m + 1.0 / self.m_w + self.r_wh ** 2 / self.I_p)
        self.c_w = 2.0 * p["worm.meshDampingRatio"] * math.sqrt(self.k_w * m_ew)
        self.c_ax = 2.0 * p["worm.axialDampingRatio"] * math.sqrt(self.k_ax * self.m_w)
        m_s = 1.0 / (self.rc ** 2 / self.J_m + self.sl ** 2 / self.m_w + (self.sl * self.r_wh) ** 2 / self.I_p)
        self.c_s = 2.0 * p["worm.frictionDampingRatio"] * math.sqrt(self.k_s * m_s)
        self.c_t = 2.0 * p["table.frictionDampingRatio"] * math.sqrt(self.k_t * self.I_t)

        # --- state layout ---
        self.chain_size = 1 if self.rigid else 3
        self.n_coords = 1 + self.n_chains * self.chain_size
        self.masses = [self.I_t]
        for _ in range(self.n_chains):
            self.masses += [self.I_p] if self.rigid else [self.J_m, self.m_w, self.I_p]
        self.x = [0.0] * (2 * self.n_coords)
        self.slip = [0.0] * (1 + self.n_chains)   # table, worm A, worm B slip positions
        self.inputs = (0.0, 0.0, 0.0)             # motorA.torque, motorB.torque, table.loadTorque

        # --- integrator step ---
        freqs = self.natural_frequencies()
        self.omega_max = freqs[-1]
        h_user = p["solver.internalStep"]
        if h_user > 0.0:
            self.h = h_user
        else:
            h_raw = STEP_RULE_FACTOR / self.omega_max
            self.h = STEP_RULE_BASE / math.ceil(STEP_RULE_BASE / h_raw)
        # below a micronewton the preload deflects nothing measurable (and the Newton steps,
        # scaled to the deflections, would underflow): start undeformed
        if assemble and self.F0 > MIN_ASSEMBLY_FORCE:
            self.assemble()

    # ------------------------------------------------------------------
    # Kinematics helpers
    # ------------------------------------------------------------------
    def chain_coords(self, c: int) -> dict:
        """Coordinate indices (into ``q``) of chain ``c`` (0 = A, 1 = B)."""
        base = 1 + c * self.chain_size
        if self.rigid:
            return {"p": base}
        return {"phi": base, "z": base + 1, "p": base + 2}

    def mesh_phase(self, theta_p: float, theta_2: float) -> float:
        """Mesh phase psi [rad] = z1 (w1 theta_p + w2 rho theta_2)."""
        return self.z1 * (self.w1 * theta_p + self.w2r * theta_2)

    def _worm_mesh(self, x, base: int):
        """Worm mesh of the chain whose state starts at ``x[base]``.

        Returns the deflection delta_w [m], the mesh force P_w [N], the contact
        state, the thread-direction coordinate x_s [m] and the sliding
        velocity v_s [m/s].
        """
        phi, wphi, z, wz, thp, wp = x[base:base + 6]
        rwh = self.r_wh
        dw = self.a * phi + z - rwh * thp
        Pw, _, contact = _contact(dw, self.a * wphi + wz - rwh * wp, self.k_w, self.c_w, self.b_w, False)
        xs = self.rc * phi - self.sl * (z - rwh * thp)
        vs = self.rc * wphi - self.sl * (wz - rwh * wp)
        return dw, Pw, contact, xs, vs

    def ste(self, psi: float) -> tuple[float, float]:
        """Static transmission error eps(psi) [m] and d eps / d psi [m/rad]."""
        e = ed = 0.0
        for n, amp, ph in self.ste_harmonics:
            arg = n * psi + ph
            e += amp * math.sin(arg)
            ed += n * amp * math.cos(arg)
        return e, ed

    # ------------------------------------------------------------------
    # Equations of motion
    # ------------------------------------------------------------------
    def derivatives(self, x, inputs=None, friction_override=None, out=None):
        """Time derivative of the state ``x`` with the slip positions held.

        ``friction_override`` (worm friction forces per chain, table torque)
        replaces the friction elements, for the static assembly solve.
        ``out``, if a dict, receives the named forces.
        """
        TA, TB, TL = self.inputs if inputs is None else inputs
        th2, w2 = x[0], x[1]
        dx = [0.0] * len(x)
        dx[0] = w2
        # table bearing friction
        if friction_override is not None:
            T_fric = friction_override[-1]
        elif self.table_friction:
            lim = stribeck_limit(w2, 1.0, self.T_c, self.T_s, self.w_st)
            T_fric = friction_force(th2 - self.slip[0], w2, self.k_t, self.c_t, lim) + self.c_tv * w2
        else:
            T_fric = self.c_tv * w2
        Q2 = TL - T_fric
        # preload spring (mode 1, compliant worm stages)
        if self.k_p or self.F0:
            Fp = self.F0 - self.k_p * (x[4] - x[10])
        else:
            Fp = 0.0
        r1, r2, z1 = self.r1, self.r2, self.z1
        for c in range(self.n_chains):
            base = 2 + 2 * c * self.chain_size
            Tm = TA if c == 0 else TB
            if self.rigid:
                thp, wp = x[base], x[base + 1]
                Qp = self.i_w * Tm - self.c_motor * self.i_w ** 2 * wp
                ip = base
            else:
                phi, wphi, z, wz, thp, wp = x[base:base + 6]
                a, rwh = self.a, self.r_wh
                dw, Pw, cw, xs, vs = self._worm_mesh(x, base)
                # worm friction along the thread
                if friction_override is not None:
                    Ff = friction_override[c]
                elif self.worm_friction:
                    lim = stribeck_limit(vs, abs(Pw) * self.inv_normal, self.mu, self.mu_s, self.v_st)
                    Ff = friction_force(xs - self.slip[c + 1], vs, self.k_s, self.c_s, lim)
                else:
                    Ff = 0.0
                Qphi = Tm - Pw * a - Ff * self.rc - self.c_motor * wphi
                Qz = -Pw + Ff * self.sl - self.k_ax * z - self.c_ax * wz + (Fp if c == 0 else -Fp)
                Qp = Pw * rwh - Ff * self.sl * rwh
                dx[base] = wphi
                dx[base + 1] = Qphi / self.J_m
                dx[base + 2] = wz
                dx[base + 3] = Qz / self.m_w
                ip = base + 4
                if out is not None:
                    out[f"worm{'AB'[c]}.force"] = Pw
                    out[f"worm{'AB'[c]}.frictionForce"] = Ff
                    out[f"worm{'AB'[c]}.contact"] = cw
                    out[f"worm{'AB'[c]}.deflection"] = dw
            # gear mesh c (paper eqs. 1-3)
            psi = z1 * (self.w1 * thp + self.w2r * th2)
            psid = z1 * (self.w1 * wp + self.w2r * w2)
            arg = psi + self.phi_k
            K = self.k_m + self.k_n * math.cos(arg)
            eps, epsp = self.ste(psi) if self.ste_harmonics else (0.0, 0.0)
            delta = r1 * thp - r2 * th2
            u = delta - eps
            ud = r1 * wp - r2 * w2 - epsp * psid
            P, f, contact = _contact(u, ud, K, self.c_mesh, self.b, self.damping_in_gap)
            if self.energy_consistent:
                # generalised forces of U = K(psi) f(u)^2 / 2 with u = delta - eps(psi)
                half_dK = -0.5 * self.k_n * math.sin(arg) * f * f
                Qp -= P * (r1 - epsp * z1 * self.w1) + half_dK * z1 * self.w1
                Q2 -= P * (-r2 - epsp * z1 * self.w2r) + half_dK * z1 * self.w2r
            else:
                Qp -= P * r1
                Q2 += P * r2
            dx[ip] = wp
            dx[ip + 1] = Qp / self.I_p
            if out is not None:
                m = "AB"[c]
                out[f"mesh{m}.force"] = P
                out[f"mesh{m}.te"] = delta
                out[f"mesh{m}.contact"] = contact
                out[f"mesh{m}.stiffness"] = K
                out[f"mesh{m}.phase"] = psi
                out[f"mesh{m}.elasticDeflection"] = f
        dx[1] = Q2 / self.I_t
        if out is not None:
            out["preload.force"] = Fp
            out["table.frictionTorque"] = T_fric
        return dx

    # ------------------------------------------------------------------
    # Integration
    # ------------------------------------------------------------------
    def set_inputs(self, motor_a: float, motor_b: float, table_load: float) -> None:
        """Set the input torques [N.m]; non-finite values raise ``ValueError``."""
        for name, v in (("motorA.torque", motor_a), ("motorB.torque", motor_b), ("table.loadTorque", table_load)):
            if not math.isfinite(v):
                raise ValueError(f"input {name} = {v!r} is not finite")
        self.inputs = (float(motor_a), float(motor_b), float(table_load))

    def rk4_step(self, h: float) -> None:
        """One classical RK4 step of length ``h`` [s], then the friction return mapping."""
        x = self.x
        f = self.derivatives
        k1 = f(x)
        k2 = f([xi + 0.5 * h * ki for xi, ki in zip(x, k1)])
        k3 = f([xi + 0.5 * h * ki for xi, ki in zip(x, k2)])
        k4 = f([xi + h * ki for xi, ki in zip(x, k3)])
        h6 = h / 6.0
        self.x = [xi + h6 * (a + 2.0 * b + 2.0 * c + d) for xi, a, b, c, d in zip(x, k1, k2, k3, k4)]
        self._update_slip()

    def _update_slip(self) -> None:
        """Plastic correction of every friction element at the accepted state."""
        x = self.x
        if self.table_friction:
            lim = stribeck_limit(x[1], 1.0, self.T_c, self.T_s, self.w_st)
            e = return_map(x[0] - self.slip[0], self.k_t, lim)
            self.slip[0] = x[0] - e
        if self.worm_friction:
            for c in range(self.n_chains):
                _, Pw, _, xs, vs = self._worm_mesh(x, 2 + 6 * c)
                lim = stribeck_limit(vs, abs(Pw) * self.inv_normal, self.mu, self.mu_s, self.v_st)
                e = return_map(xs - self.slip[c + 1], self.k_s, lim)
                self.slip[c + 1] = xs - e

    def substeps(self, step: float) -> tuple[int, float]:
        """Number and length of internal steps for a communication step [s].

        A step that is a whole multiple of the internal step ``h`` uses ``h``
        itself, so results do not depend on the communication step.
        """
        if not (step > 0.0 and math.isfinite(step)):
            raise ValueError(f"communication step size {step!r} must be positive and finite")
        n = round(step / self.h)
        if n >= 1 and abs(n * self.h - step) <= 1e-9 * step:
            return n, self.h
        n = math.ceil(step / self.h)
        return n, step / n

    def advance(self, step: float) -> None:
        """Integrate over one communication step [s] with the inputs held.

        Raises ``DivergenceError`` if the state becomes non-finite or
        unbounded; the state before the step is then restored.
        """
        n, h = self.substeps(step)
        saved = (list(self.x), list(self.slip))
        try:
            for _ in range(n):
                self.rk4_step(h)
            bad = next((i for i, v in enumerate(self.x) if not abs(v) <= DIVERGENCE_BOUND), None)
        except (OverflowError, ValueError, ZeroDivisionError):
            bad = -1
        if bad is not None:
            self.x, self.slip = saved
            raise DivergenceError(
                f"state diverged within the step (internal step {h:.3e} s; the stability limit of RK4 "
                f"is about 2.8/omega_max = {2.8 / self.omega_max:.3e} s); reduce solver.internalStep "
                "or set it to 0 for the automatic rule")

    # ------------------------------------------------------------------
    # Derived quantities
    # ------------------------------------------------------------------
    def outputs(self) -> dict:
        """Named outputs at the current state (SI units)."""
        out: dict = {}
        x = self.x
        self.derivatives(x, out=out)
        th2 = x[0]
        out["table.angle"] = th2
        out["table.speed"] = x[1]
        for c, m in enumerate("AB"):
            if c < self.n_chains:
                cc = self.chain_coords(c)
                if self.rigid:
                    angle, speed = self.i_w * x[2 * cc["p"]], self.i_w * x[2 * cc["p"] + 1]
                else:
                    angle, speed = x[2 * cc["phi"]], x[2 * cc["phi"] + 1]
            else:
                angle = speed = 0.0
                for key in ("force", "te", "contact", "stiffness", "phase", "elasticDeflection"):
                    out[f"mesh{m}.{key}"] = 0
            out[f"motor{m}.angle"] = angle
            out[f"motor{m}.speed"] = speed
            for key in ("force", "frictionForce", "contact", "deflection"):
                out.setdefault(f"worm{m}.{key}", 0)
        out["drive.te"] = th2 - out["motorA.angle"] / (self.i_w * self.rho)
        out["system.energy"] = self.energy()
        return out

    def energy(self) -> float:
        """Kinetic plus elastic energy [J] (preload spring relative to its assembly length)."""
        x = self.x
        e = 0.5 * sum(m * x[2 * k + 1] ** 2 for k, m in enumerate(self.masses))
        out: dict = {}
        self.derivatives(x, out=out)
        for c in range(self.n_chains):
            m = "AB"[c]
            e += 0.5 * out[f"mesh{m}.stiffness"] * out[f"mesh{m}.elasticDeflection"] ** 2
            if not self.rigid:
                base = 2 + 6 * c
                dw, _, _, xs, _ = self._worm_mesh(x, base)
                _, fw, _ = _contact(dw, 0.0, self.k_w, 0.0, self.b_w, False)
                e += 0.5 * self.k_w * fw ** 2 + 0.5 * self.k_ax * x[base + 2] ** 2
                if self.worm_friction:
                    e += 0.5 * self.k_s * (xs - self.slip[c + 1]) ** 2
        if self.k_p or self.F0:
            d = x[4] - x[10]
            e += -self.F0 * d + 0.5 * self.k_p * d * d
        if self.table_friction:
            e += 0.5 * self.k_t * (x[0] - self.slip[0]) ** 2
        return e

    def stiffness_matrix(self) -> list[list[float]]:
        """Linearised stiffness matrix [SI] with every contact engaged and every friction stuck.

        Gear meshes use k_m + |k_n| (the stiffest point of the mesh cycle).
        """
        n = self.n_coords
        kmat = [[0.0] * n for _ in range(n)]

        def add(k, vec):
            for i, gi in vec.items():
                for j, gj in vec.items():
                    kmat[i][j] += k * gi * gj

        if self.table_friction:
            add(self.k_t, {0: 1.0})
        for c in range(self.n_chains):
            cc = self.chain_coords(c)
            add(self.k_m + abs(self.k_n), {cc["p"]: self.r1, 0: -self.r2})
            if not self.rigid:
                add(self.k_w, {cc["phi"]: self.a, cc["z"]: 1.0, cc["p"]: -self.r_wh})
                add(self.k_ax, {cc["z"]: 1.0})
                if self.worm_friction:
                    add(self.k_s, {cc["phi"]: self.rc, cc["z"]: -self.sl, cc["p"]: self.sl * self.r_wh})
        if self.k_p:
            add(self.k_p, {self.chain_coords(0)["z"]: 1.0, self.chain_coords(1)["z"]: -1.0})
        return kmat

    def natural_frequencies(self) -> list[float]:
        """Undamped natural frequencies [rad/s] of :meth:`stiffness_matrix`, ascending."""
        kmat = self.stiffness_matrix()
        s = [1.0 / math.sqrt(m) for m in self.masses]
        n = self.n_coords
        a = [[kmat[i][j] * s[i] * s[j] for j in range(n)] for i in range(n)]
        return [math.sqrt(max(lam, 0.0)) for lam in symmetric_eigenvalues(a)]

    # ------------------------------------------------------------------
    # Preloaded assembly state
    # ------------------------------------------------------------------
    def assemble(self) -> None:
        """Put the drive at its preloaded assembly equilibrium.

        The nuts are tightened with both worm shafts held (phi_A = phi_B = 0),
        no input torques and a free table: solve the static equilibrium for
        (z_A, theta_1, theta_2, theta_3, z_B) and the worm friction forces
        that hold the worms, with mesh A on its +1 flank and mesh B on -1.
        The friction elements start with the strain that carries those
        forces, clipped to mu_s N where the worm cannot self-lock.  If the
        preload is too weak to close the gaps against the axial supports, the
        drive assembles with both gear meshes open (:meth:`_assemble_open`).
        """
        ia, ib = self.chain_coords(0), self.chain_coords(1)
        unknown_q = [ia["z"], ia["p"], 0, ib["p"], ib["z"]]
        d_g = self.F0 * self.r_wh / (self.r1 * self.k_m)
        d_w = self.F0 / self.k_w

        # contact-side initial guess
        q = [0.0] * self.n_coords
        for _ in range(3):
            for cc, s in ((ia, 1.0), (ib, -1.0)):
                eps, _ = self.ste(self.mesh_phase(q[cc["p"]], q[0])) if self.ste_harmonics else (0.0, 0.0)
                q[cc["p"]] = (self.r2 * q[0] + eps + s * (self.b + d_g)) / self.r1
                q[cc["z"]] = s * (self.b_w + d_w) + self.r_wh * q[cc["p"]]
        y = [q[i] for i in unknown_q] + [-self.F0 * self.a / self.rc, self.F0 * self.a / self.rc]

        def residual(yv):
            qq = list(q)
            for k, i in enumerate(unknown_q):
                qq[i] = yv[k]
            xx = [0.0] * (2 * self.n_coords)
            for k in range(self.n_coords):
                xx[2 * k] = qq[k]
            d = self.derivatives(xx, inputs=(0.0, 0.0, 0.0), friction_override=(yv[5], yv[6], 0.0))
            return [self.masses[k] * d[2 * k + 1] for k in range(self.n_coords)], xx

        # finite-difference steps well inside the contact: the forces are piecewise linear and a
        # step larger than the expected deflection would cross into the backlash gap
        dz = 1e-3 * min(d_w, d_g)
        steps = [dz, dz / self.r1, dz / self.r1, dz / self.r1, dz] + [1e-6 * self.F0] * 2
        try:
            for _ in range(20):
                r0, xx = residual(y)
                jac = [[0.0] * 7 for _ in range(7)]
                for j in range(7):
                    yj = list(y)
                    yj[j] += steps[j]
                    rj, _ = residual(yj)
                    for i in range(7):
                        jac[i][j] = (rj[i] - r0[i]) / steps[j]
                dy = solve(jac, [-v for v in r0])
                y = [a + b for a, b in zip(y, dy)]
                if all(abs(d) <= 1e-13 + 1e-12 * abs(v) for d, v in zip(dy[:5], y[:5])):
                    break
            out: dict = {}
            _, xx = residual(y)
            self.derivatives(xx, inputs=(0.0, 0.0, 0.0), friction_override=(y[5], y[6], 0.0), out=out)
            preloaded = (out["meshA.contact"], out["meshB.contact"]) == (1, -1)
        except ValueError:
            preloaded = False
        if not preloaded:
            self._assemble_open()
            return
        _, xx = residual(y)
        self.x = xx
        self.slip = [0.0, 0.0, 0.0]
        self.slip[0] = xx[0]
        out: dict = {}
        self.derivatives(xx, inputs=(0.0, 0.0, 0.0), friction_override=(y[5], y[6], 0.0), out=out)
        for c, cc in enumerate((ia, ib)):
            phi, z, thp = xx[2 * cc["phi"]], xx[2 * cc["z"]], xx[2 * cc["p"]]
            xs = self.rc * phi - self.sl * (z - self.r_wh * thp)
            ff = y[5 + c]
            if self.worm_friction:
                lim = self.mu_s * abs(out[f"worm{'AB'[c]}.force"]) * self.inv_normal
                ff = max(-lim, min(lim, ff))
                self.slip[c + 1] = xs - ff / self.k_s
            else:
                self.slip[c + 1] = xs

    def _assemble_open(self) -> None:
        """Assembly state when the preload cannot close the gaps of the force path.

        The spring pushes the worms apart against their axial supports only,
        z_A = -z_B = F_0 / (k_ax + 2 k_p), and each wheel/small gear rests where
        neither its worm mesh nor its gear mesh carries force: inside both
        gaps, at the middle of their overlap (table at 0).  Raises
        ``ValueError`` if the gaps do not overlap, i.e. no force-free state exists.
        """
        ia, ib = self.chain_coords(0), self.chain_coords(1)
        zc = self.F0 / (self.k_ax + 2.0 * self.k_p)
        x = [0.0] * (2 * self.n_coords)
        for cc, sgn in ((ia, 1.0), (ib, -1.0)):
            z = sgn * zc
            theta = 0.0
            for _ in range(3):  # the STE depends weakly on the angle through the mesh phase
                eps, _ = self.ste(self.mesh_phase(theta, 0.0)) if self.ste_harmonics else (0.0, 0.0)
                lo = max((eps - self.b) / self.r1, (z - self.b_w) / self.r_wh)
                hi = min((eps + self.b) / self.r1, (z + self.b_w) / self.r_wh)
                if lo > hi:
                    raise ValueError("no assembly equilibrium found: the preload closes no consistent contact "
                                     "and the gaps leave no force-free position; check preload.assemblyForce, "
                                     "worm.axialStiffness, mesh.backlash and worm.backlash")
                theta = 0.5 * (lo + hi)
            x[2 * cc["z"]] = z
            x[2 * cc["p"]] = theta
        self.x = x
        self.slip = [0.0] + [self.rc * x[2 * cc["phi"]] - self.sl * (x[2 * cc["z"]] - self.r_wh * x[2 * cc["p"]])
                             for cc in (ia, ib)]

    # ------------------------------------------------------------------
    # State snapshots
    # ------------------------------------------------------------------
    def get_state(self) -> dict:
        """A JSON-serialisable copy of the dynamic state."""
        return {"x": list(self.x), "slip": list(self.slip), "inputs": list(self.inputs)}

    def set_state(self, state: dict) -> None:
        """Restore a state from :meth:`get_state`."""
        x, slip = list(map(float, state["x"])), list(map(float, state["slip"]))
        if len(x) != len(self.x) or len(slip) != len(self.slip):
            raise ValueError("state does not match this model's structure")
        self.x, self.slip = x, slip
        self.inputs = tuple(map(float, state["inputs"]))
