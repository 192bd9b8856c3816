"""Units of the reports: the factors and the unit of every JSON field, each defined once here.

Everything inside the harness and the FMU is SI; reports give table angles
in arcsec, the unit rotary-table users read.

Each JSON file the commands write carries a ``units`` object: the unit of
every numeric field, by dotted path (``gains.kp``; a list adds nothing to the
path, so ``rows.lost_motion_arcsec`` is the unit of that key in every row).
:func:`unit_of` finds a field's unit, in this order:

1. the field's full path in :data:`PATH_UNITS`;
2. an FMU parameter name (``plant.mesh.backlash``): its unit in
   :data:`double_worm_drive.parameters.SPECS` (``"1"`` when it has none);
3. a sweep-table prefix (``gain.``, ``m.``, ``opt.``, ``lin.``, ``param.``)
   is dropped and the rest looked up;
4. the key in :data:`KEY_UNITS` (gains, ISO 230-2 symbols, counts);
5. the key's unit suffix in :data:`SUFFIX_UNITS` (``_arcsec``, ``_s``, ...).

A field none of these name has no unit; the test over every command's JSON
fails for it, so a new field needs a suffix or an entry here.
"""
from __future__ import annotations

import math

#: Arcseconds per radian, 180 * 3600 / pi.
ARCSEC_PER_RAD = 180.0 * 3600.0 / math.pi

#: Unit of a dimensionless number or a count.
ONE = "1"

#: Units by the full dotted path of a field, where its key alone would mislead.
PATH_UNITS = {
    "scope.positions": "rad",
    "scope.iso_targets": "rad",
    "cost_weights.A": ONE,
    "cost_weights.spike": ONE,
    "cost_weights.settling_s": "arcsec/s",
}

#: Units by key, for keys without a unit suffix.
KEY_UNITS = {
    # PID gains (harness.servo.controllers.PIDGains)
    "kp": "N.m/rad", "ki": "N.m/(rad.s)", "kd": "N.m.s/rad", "tf": "s",
    # P-PI cascade gains (CascadeGains); velocities referred to the table
    "kv": "1/s", "kp_v": "N.m.s/rad", "ki_v": "N.m/rad",
    # ISO 230-2 results (harness.metrics.iso230.evaluate), table angles
    **{k: "arcsec" for k in ("A", "A_up", "A_down", "B", "B_mean", "B_i", "E", "E_up", "E_down", "M",
                             "R", "R_up", "R_down", "R_i", "R_up_i", "R_down_i",
                             "mean", "mean_up", "mean_down", "s_up", "s_down")},
    # the tuning cost J = A + 0.5 spike + 100 s^-1 settling, in arcsec
    "cost": "arcsec",
    # counts, indices and dimensionless ratios
    **{k: ONE for k in ("schema_version", "repeats", "runs", "cycles", "sine_cycles", "iso_runs", "n_targets",
                        "points", "failed", "linearly_stable", "limit_cycles", "limit_cycles_in_stable_region",
                        "rejected_by_margins", "worker", "meshA_contact_at_plus_minus",
                        "meshB_contact_at_plus_minus", "mesh_preload_per_assembly_force")},
}

def _servo_units() -> dict:
    """The industrial servo's settings and inverse-model constants (their one definition, in the physics package)."""
    from double_worm_drive.control.feedforward import FEEDFORWARD_UNITS
    from double_worm_drive.control.industrial import SETTING_UNITS

    return {**FEEDFORWARD_UNITS, **SETTING_UNITS, "torque_limit": SETTING_UNITS["torque_limit_a"]}


KEY_UNITS.update(_servo_units())
KEY_UNITS.update({k: ONE for k in ("peak_ratio", "rms_ratio", "designs_evaluated", "cycles")})

#: Units by key suffix, longest first (``stiffness_Nm_per_arcsec`` before ``_arcsec``).
SUFFIX_UNITS = (
    ("_Nm_per_arcsec", "N.m/arcsec"),
    ("_arcsec", "arcsec"),
    ("_rad_s2", "rad/s2"),
    ("_rad_s", "rad/s"),
    ("_rad", "rad"),
    ("_deg", "deg"),
    ("_dB", "dB"),
    ("_percent", "%"),
    ("_Hz", "Hz"),
    ("_Nm", "N.m"),
    ("_N", "N"),
    ("_m", "m"),
    ("_s", "s"),
)

#: Prefixes of the sweep-table columns (harness.campaigns): dropped before the lookup.
TABLE_PREFIXES = ("gain.", "m.", "raw.", "opt.", "lin.", "param.")


def _parameter_unit(name: str) -> str | None:
    """Unit of an FMU parameter by its FMI name (``"1"`` for a dimensionless one), else None."""
    from double_worm_drive.parameters import SPECS

    spec = SPECS.get(name)
    return None if spec is None else (spec.unit or ONE)


def key_unit(key: str) -> str | None:
    """Unit of a field by its key alone (steps 2 to 5 of the module docstring), or None."""
    unit = _parameter_unit(key)
    if unit is not None:
        return unit
    for prefix in TABLE_PREFIXES:
        if key.startswith(prefix) and len(key) > len(prefix):
            return key_unit(key[len(prefix):])
    if key in KEY_UNITS:
        return KEY_UNITS[key]
    for suffix, unit in SUFFIX_UNITS:
        if key.endswith(suffix) and len(key) > len(suffix):
            return unit
    return None


def unit_of(path: str, key: str | None = None) -> str | None:
    """Unit of the field at dotted ``path`` whose own key is ``key`` (default: the last path part)."""
    if path in PATH_UNITS:
        return PATH_UNITS[path]
    return key_unit(key if key is not None else path.rpartition(".")[2])


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _fields(value, path: str, key: str):
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _fields(v, f"{path}.{k}" if path else str(k), str(k))
    elif isinstance(value, (list, tuple)):
        for v in value:
            yield from _fields(v, path, key)
    elif value is None or _is_number(value):
        yield path, key


def numeric_fields(payload: dict) -> list[tuple[str, str]]:
    """``(path, key)`` of every numeric field of a JSON-like ``payload``, each once, in order.

    A field is numeric when it holds a number, null (a non-finite number
    written strictly) or lists of them; lists add nothing to the path.
    Strings and booleans are not numeric.
    """
    return list(dict.fromkeys(_fields(payload, "", "")))


def units_of(payload: dict) -> dict:
    """``{dotted path: unit}`` of every numeric field of ``payload`` that has a unit (:func:`unit_of`)."""
    units = {}
    for path, key in numeric_fields(payload):
        unit = unit_of(path, key)
        if unit is not None:
            units[path] = unit
    return units
