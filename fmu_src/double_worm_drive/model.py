"""The drive model: parameters, state and stepping in one object (the FMU slave's physics).

:class:`DriveModel` validates the parameters once, derives the constants
(:mod:`.constants`), chooses the internal step from the modes
(:mod:`.linearisation`, :mod:`.integrator`), starts from the preloaded
assembly (:mod:`.assembly`) and then advances its state one communication
step at a time.  Its public interface is what the harness and the slaves
use; the equations themselves are the pure functions of :mod:`.equations`.
No numpy: the FMU runtime imports only the standard library.
"""
from __future__ import annotations

import math

from . import assembly, equations, integrator, linearisation
from .constants import DriveConstants, drive_constants
from .elements import mesh_phase, ste
from .integrator import DivergenceError
from .layout import StateLayout
from .parameters import validate
from .presets import PRESETS

__all__ = ["DriveModel", "DivergenceError"]


class DriveModel:
    """The drive's state and its fixed-step integration.

    Parameters
    ----------
    values : dict
        Parameter values by FMI name (see ``parameters.PARAMETERS``);
        missing names take their defaults.  Invalid values raise ``ValueError``.
    assemble : bool
        Start from the preloaded assembly equilibrium (mode 1) instead of the
        undeformed state.

    Attributes
    ----------
    params : dict
        The validated parameters, every FMI name.
    preset_values : dict
        The preset's radii, mean stiffness, stiffness ratio and STE amplitudes.
    constants : DriveConstants
        The derived coefficients the equations use.
    layout : StateLayout
        Which state entry is which coordinate.
    omega_max : float
        Highest natural frequency of the linearised model [rad/s].
    h : float
        Internal RK4 step [s] (``solver.internalStep`` or the automatic rule).
    """

    def __init__(self, values: dict | None = None, assemble: bool = True):
        p = validate(values or {})
        self.params = p
        self.preset_values = PRESETS[p["preset"]](p)
        self.constants: DriveConstants = drive_constants(p)
        self.layout: StateLayout = self.constants.layout
        self._x = [0.0] * self.layout.n_states
        self._slip = [0.0] * (1 + self.constants.n_chains)   # table, worm A, worm B slip positions
        self.inputs = (0.0, 0.0, 0.0)             # motorA.torque, motorB.torque, table.loadTorque
        self.omega_max = linearisation.natural_frequencies(self.constants)[-1]
        h_user = p["solver.internalStep"]
        self.h = h_user if h_user > 0.0 else integrator.automatic_step(self.omega_max)
        if assemble and assembly.needs_assembly(self.constants):
            self._x, self._slip = assembly.assemble(self.constants)

    # --- structure -------------------------------------------------------------
    @property
    def mode(self) -> int:
        """drive.mode: 1 double worm drive, 0 single-worm baseline."""
        return self.constants.mode

    @property
    def n_chains(self) -> int:
        """Number of worm chains (2 in drive.mode 1)."""
        return self.constants.n_chains

    @property
    def rigid(self) -> bool:
        """True for the rigid, lossless worm stage."""
        return self.constants.rigid

    @property
    def total_ratio(self) -> float:
        """Motor angle per table angle, i_w r2 / r1 [1]."""
        return self.constants.i_w * self.constants.rho

    # --- state -------------------------------------------------------------------
    @property
    def state(self) -> list:
        """A copy of the state vector x = [q_0, v_0, q_1, v_1, ...] (SI, :mod:`.layout` order)."""
        return list(self._x)

    @state.setter
    def state(self, x) -> None:
        x = [float(v) for v in x]
        if len(x) != self.layout.n_states:
            raise ValueError(f"state has {len(x)} entries; this model has {self.layout.n_states}")
        if not all(math.isfinite(v) for v in x):
            raise ValueError("state entries must be finite")
        self._x = x

    def get_state(self) -> dict:
        """A JSON-serialisable copy of the dynamic state (state vector, slip positions, inputs)."""
        return {"x": list(self._x), "slip": list(self._slip), "inputs": list(self.inputs)}

    def set_state(self, state: dict) -> None:
        """Restore a state from :meth:`get_state`; a malformed one raises ``ValueError`` and changes nothing."""
        try:
            x, slip = list(map(float, state["x"])), list(map(float, state["slip"]))
            inputs = tuple(map(float, state["inputs"]))
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"malformed model state: {exc!r}") from None
        if len(x) != len(self._x) or len(slip) != len(self._slip) or len(inputs) != 3:
            raise ValueError("state does not match this model's structure")
        if not all(math.isfinite(v) for v in x + slip + list(inputs)):
            raise ValueError("state entries must be finite")
        self._x, self._slip, self.inputs = x, slip, inputs

    # --- integration -----------------------------------------------------------
    def set_inputs(self, motor_a: float, motor_b: float, table_load: float) -> None:
        """Set the input torques [N.m]; non-finite values raise ``ValueError``."""
        for name, v in (("motorA.torque", motor_a), ("motorB.torque", motor_b), ("table.loadTorque", table_load)):
            if not math.isfinite(v):
                raise ValueError(f"input {name} = {v!r} is not finite")
        self.inputs = (float(motor_a), float(motor_b), float(table_load))

    def rk4_step(self, h: float) -> None:
        """One internal step of length ``h`` [s]: RK4, then the friction return mapping."""
        self._x, self._slip = integrator.step_once(self.constants, self._x, self._slip, self.inputs, h)

    def substeps(self, step: float) -> tuple[int, float]:
        """Number and length of internal steps for a communication step [s]."""
        return integrator.substeps(self.h, step)

    def advance(self, step: float) -> None:
        """Integrate over one communication step [s] with the inputs held.

        Raises ``DivergenceError`` if the state becomes non-finite or
        unbounded; the state before the step is then kept.
        """
        self._x, self._slip = integrator.advance(self.constants, self._x, self._slip, self.inputs,
                                                 self.h, step, self.omega_max)

    # --- derived quantities ----------------------------------------------------
    def derivatives(self, x=None, inputs=None, out=None) -> list:
        """Time derivative at state ``x`` (default: the model's) and ``inputs`` (default: the model's)."""
        return equations.derivatives(self.constants, self._x if x is None else list(x), self._slip,
                                     self.inputs if inputs is None else inputs, out=out)

    def outputs(self) -> dict:
        """Named outputs at the current state (FMI output names, SI units)."""
        return equations.outputs(self.constants, self._x, self._slip, self.inputs)

    def energy(self) -> float:
        """Kinetic plus elastic energy [J] (preload spring relative to its assembly length)."""
        return equations.energy(self.constants, self._x, self._slip)

    def mesh_phase(self, theta_p: float, theta_2: float) -> float:
        """Mesh phase psi [rad] = z1 (w1 theta_p + w2 rho theta_2)."""
        return mesh_phase(self.constants, theta_p, theta_2)

    def ste(self, psi: float) -> tuple[float, float]:
        """Static transmission error eps(psi) [m] and d eps / d psi [m/rad]."""
        return ste(self.constants, psi)

    def stiffness_matrix(self) -> list[list[float]]:
        """Linearised stiffness matrix [SI]: every contact engaged, every friction stuck."""
        return linearisation.stiffness_matrix(self.constants)

    def natural_frequencies(self) -> list[float]:
        """Undamped natural frequencies [rad/s] of :meth:`stiffness_matrix`, ascending."""
        return linearisation.natural_frequencies(self.constants)

    def table_stiffness(self, held=()) -> float:
        """Static stiffness at the table [N.m/rad] with the coordinates ``held`` fixed (static condensation)."""
        return linearisation.table_stiffness(self.constants, held)
