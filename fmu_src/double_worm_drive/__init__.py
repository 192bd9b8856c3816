"""Physics of the double worm-gear anti-backlash rotary-table drive (standard library only).

The mechanism and the gear-mesh model (eqs. 1-3, 8) follow "Nonlinear Dynamic Characteristics of a Double Worm Gear Anti-Backlash Drive Mechanism"
("the paper"); docs/model.md lists each deviation from it.

The package is the readable, executable specification of the plant that the
FMUs run, and the model the harness designs and checks against:

* :mod:`.parameters` the one parameter table (FMI names, units, ranges) and validation;
* :mod:`.presets` the paper / ISO 6336-1 / custom gear-mesh quantities;
* :mod:`.constants` the coefficients derived from them; :mod:`.layout` the named state layout;
* :mod:`.elements` one function per force element; :mod:`.friction` the stick-slip element;
* :mod:`.equations` equations of motion, return mapping, energy, outputs;
* :mod:`.integrator` RK4, the step rule and the divergence guard;
* :mod:`.assembly` the preloaded assembly; :mod:`.linearisation` stiffness, modes, condensation;
* :mod:`.preload` closed-form preload statics; :mod:`.paper_configuration` the paper's single mesh;
* :mod:`.signals` the FMU's inputs, outputs and calculated parameters;
* :mod:`.model` :class:`DriveModel`, which ties them together;
* :mod:`.controller` the position controller of ``PositionController.fmu``.

The FMU slaves that wrap it are in ``slaves/`` (package data, not imported here).
"""
from .integrator import DivergenceError
from .model import DriveModel
from .parameters import PARAMETERS, defaults, validate

__all__ = ["DriveModel", "DivergenceError", "PARAMETERS", "defaults", "validate"]
