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
from .parameters import validate, value_text
from .presets import PRESETS

__all__ = ["DriveModel", "DivergenceError", "bundled_kernel"]

_BUNDLED: dict = {}


def bundled_kernel():
    """The compiled kernel shipped next to this package (``c/`` after an FMU build): ``(library, note)``.

    ``library`` is None when there is none or it does not load; ``note`` then
    says why.  Loaded once per process: a library stays mapped even after its
    file is gone (an FMU's extraction folder removed while its modules live on).
    """
    if "result" not in _BUNDLED:
        from .compiled import C_DIR, load_kernel, library_filename

        path = C_DIR / library_filename()
        try:
            _BUNDLED["result"] = (load_kernel(path), "")
        except OSError as exc:
            _BUNDLED["result"] = (None, str(exc))
    return _BUNDLED["result"]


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
    kernel : compiled.KernelLibrary or None
        Step with the compiled C kernel (bit-identical, much faster)
        instead of the Python functions of :mod:`.equations` and
        :mod:`.integrator`; default :attr:`default_kernel` (None: Python).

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
    kernel : str
        ``"python"`` or ``"compiled"``: the stepping in use.
    """

    #: Kernel library used when none is given (None: the Python kernel); the tests set it to run
    #: every physics test on both kernels.
    default_kernel = None

    def __init__(self, values: dict | None = None, assemble: bool = True, kernel=None):
        p = validate(values or {})
        self.params = p
        self.preset_values = PRESETS[p["preset"]](p)
        self.constants: DriveConstants = drive_constants(p)
        self.layout: StateLayout = self.constants.layout
        self._x = [0.0] * self.layout.n_states
        self._slip = [0.0] * (1 + self.constants.n_chains)   # table, worm A, worm B slip positions
        self.inputs = (0.0, 0.0, 0.0)             # motorA.torque, motorB.torque, table.loadTorque
        self.omega_max = linearisation.natural_frequencies(self.constants)[-1]
        integrator.check_modes(self.omega_max)
        h_user = p["solver.internalStep"]
        limit = integrator.stable_step_limit(self.omega_max)
        if h_user > limit:
            raise ValueError(
                f"parameter solver.internalStep = {value_text(h_user)} s exceeds RK4's stability limit "
                f"2 sqrt(2) / omega_max = {value_text(limit)} s of this drive's stiffest mode (omega_max = "
                f"{value_text(self.omega_max)} rad/s); allowed: (0, {value_text(limit)}] s, or 0 for the "
                "automatic rule")
        self.h = h_user if h_user > 0.0 else integrator.automatic_step(self.omega_max)
        integrator.check_step_rate(self.h, self.omega_max)
        if assemble and assembly.needs_assembly(self.constants):
            self._x, self._slip = assembly.assemble(self.constants)
        #: :meth:`energy` of the start state [J]: the reference of the ``system.energy`` output
        self.energy_reference = equations.energy(self.constants, self._x, self._slip)
        integrator.check_start_energy(self.energy_reference)
        library = kernel if kernel is not None else self.default_kernel
        #: why the compiled kernel is not in use although ``solver.kernel = 'auto'`` asked for it ("" if it is)
        self.kernel_note = ""
        if library is None and p["solver.kernel"] != "python":
            library, self.kernel_note = bundled_kernel()
            if library is None and p["solver.kernel"] == "compiled":
                raise ValueError(f"parameter solver.kernel = 'compiled' but the compiled kernel is not available: "
                                 f"{self.kernel_note}; allowed: 'auto' or 'python' here")
        self._stepper = None
        if library is not None:
            from .compiled import CompiledStepper

            self._stepper = CompiledStepper(library, self.constants)
        self.kernel = "python" if self._stepper is None else "compiled"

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
                raise ValueError(f"input {name} = {value_text(v)} is not finite")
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
        if self._stepper is not None:
            self._x, self._slip = self._stepper.advance(self._x, self._slip, self.inputs, self.h, step,
                                                        self.omega_max)
        else:
            self._x, self._slip = integrator.advance(self.constants, self._x, self._slip, self.inputs,
                                                     self.h, step, self.omega_max)

    # --- derived quantities ----------------------------------------------------
    def derivatives(self, x=None, inputs=None, out=None) -> list:
        """Time derivative at state ``x`` (default: the model's) and ``inputs`` (default: the model's)."""
        return equations.derivatives(self.constants, self._x if x is None else list(x), self._slip,
                                     self.inputs if inputs is None else inputs, out=out)

    def outputs(self) -> dict:
        """Named outputs at the current state (FMI output names, SI units).

        ``system.energy`` is :meth:`energy` minus :attr:`energy_reference`: the
        mechanical energy relative to the start state (the preloaded assembly at
        rest), so it is 0 at rest after assembly and never negative near it.
        """
        if self._stepper is not None:
            out = self._stepper.outputs(self._x, self._slip, self.inputs)
        else:
            out = equations.outputs(self.constants, self._x, self._slip, self.inputs)
        out["system.energy"] -= self.energy_reference
        return out

    def energy(self) -> float:
        """Kinetic plus elastic energy [J]: springs relaxed at zero deflection, the preload spring at its
        uncompressed assembly length (so the preloaded state stores -F_0 (z_A - z_B) + k_p (z_A - z_B)^2 / 2)."""
        if self._stepper is not None:
            return self._stepper.energy(self._x, self._slip)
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
