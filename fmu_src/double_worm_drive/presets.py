"""Named presets of the quantities that the paper and ISO 6336-1 disagree on.

The paper: "Nonlinear Dynamic Characteristics of a Double Worm Gear Anti-Backlash Drive Mechanism" (its Table 2).

Each preset maps the full, validated parameter dict to the gear radii used
along the line of action, the mean mesh stiffness, the stiffness
fluctuation ratio k_n/k_m and the static-transmission-error (STE)
amplitudes.  ``preset = "custom"`` takes them from the ``custom.*``
parameters.  docs/model.md compares the presets.  Pure standard library.
"""
from __future__ import annotations

import math


def paper_preset() -> dict:
    """The paper's Table 2 with its derived values m_e, F_m, omega_0.

    The paper gives m_e = 5.150 kg and F_m = 5128 N, not the radii.  F_m =
    T1 / r1 = 400 N.m / r1 gives r1 = 78.0 mm, the *tip* radius of the
    24-tooth module-6 gear (pitch 72 mm, base 67.66 mm).  m_e = I1 I2 /
    (I1 r2^2 + I2 r1^2) = 5.150 kg then fixes r2 = 578.02 mm, between the
    pitch (576 mm) and tip (582 mm) radii of the 192-tooth gear: with the
    pitch radius m_e = 5.1517 kg, which the paper apparently rounded to
    5.15 before computing omega_0.  k_m follows as m_e omega_0^2 = 1.0e7 N/m,
    and f_a = eps_1 / l = 1538.4 with l = 1 um gives eps_1 = 1.5384 mm.
    """
    I1, I2 = 3.255e-2, 46.101
    r1 = 400.0 / 5128.0
    m_e = 5.150
    r2 = math.sqrt(I2 * (1.0 / m_e - r1 * r1 / I1))
    omega0 = 1393.466
    k_m = m_e * omega0 ** 2
    return {
        "pinion_radius": r1,
        "wheel_radius": r2,
        "mean_stiffness": k_m,
        "stiffness_ratio": 0.1,
        "ste_amplitudes": (1538.4e-6, 0.0, 0.0),
    }


def iso6336_mesh_stiffness(z1: int, z2: int, face_width: float, contact_ratio: float) -> tuple[float, float]:
    """Mean mesh stiffness [N/m] and fluctuation ratio k_n/k_m of a spur pair, ISO 6336-1 method B.

    c'_th = 1/q', q' = 0.04723 + 0.15551/z1 + 0.25791/z2 [mm.um/N] (no profile
    shift), c' = c'_th C_M C_R C_B cos(beta) with C_M = 0.8, C_R = C_B = 1,
    beta = 0; c_gamma_alpha = c' (0.75 eps_alpha + 0.25) [N/(mm.um)];
    k = c x b[mm] x 1e3 [N/m].  The fluctuation ratio is the first Fourier
    harmonic of a rectangular single/double-contact wave with single-pair
    stiffness c' and double-pair stiffness 2c', normalised by the mean
    (a derived estimate, see docs/model.md).
    """
    q = 0.04723 + 0.15551 / z1 + 0.25791 / z2
    c_single = 0.8 / q  # N/(mm.um)
    c_mesh = c_single * (0.75 * contact_ratio + 0.25)
    k_mean = c_mesh * face_width * 1e3 * 1e6  # N/(mm.um) * mm -> N/um -> N/m
    # Rectangular wave: double-pair contact for a fraction (eps-1) of the mesh cycle.
    frac_double = min(max(contact_ratio - 1.0, 0.0), 1.0)
    k_first_harmonic = (2.0 / math.pi) * c_single * math.sin(math.pi * frac_double)
    mean_wave = c_single * (1.0 + frac_double)
    ratio = k_first_harmonic / mean_wave
    return k_mean, ratio


def contact_ratio(module: float, z1: int, z2: int, alpha: float) -> float:
    """Transverse contact ratio eps_alpha of a standard spur pair (addendum = module)."""
    r1, r2 = module * z1 / 2, module * z2 / 2
    ra1, ra2 = r1 + module, r2 + module
    rb1, rb2 = r1 * math.cos(alpha), r2 * math.cos(alpha)
    a = r1 + r2
    path = math.sqrt(ra1 ** 2 - rb1 ** 2) + math.sqrt(ra2 ** 2 - rb2 ** 2) - a * math.sin(alpha)
    return path / (math.pi * module * math.cos(alpha))


def iso6336_preset(values: dict) -> dict:
    """Gear radii (base circles), ISO 6336-1 mesh stiffness and ratio, and the default STE amplitudes."""
    m, z1, z2 = values["gear.module"], int(values["gear.pinionTeeth"]), int(values["gear.wheelTeeth"])
    alpha = values["gear.pressureAngle"]
    eps = contact_ratio(m, z1, z2, alpha)
    k_m, k_a = iso6336_mesh_stiffness(z1, z2, values["gear.faceWidth"], eps)
    return {
        "pinion_radius": m * z1 / 2 * math.cos(alpha),
        "wheel_radius": m * z2 / 2 * math.cos(alpha),
        "mean_stiffness": k_m,
        "stiffness_ratio": k_a,
        "ste_amplitudes": (2e-6, 0.8e-6, 0.3e-6),
    }


def custom_preset(values: dict) -> dict:
    """The preset-governed quantities taken from the ``custom.*`` parameters."""
    return {
        "pinion_radius": values["custom.pinionRadius"],
        "wheel_radius": values["custom.wheelRadius"],
        "mean_stiffness": values["custom.meanStiffness"],
        "stiffness_ratio": values["custom.stiffnessRatio"],
        "ste_amplitudes": tuple(values[f"custom.ste{n}.amplitude"] for n in (1, 2, 3)),
    }


#: Named presets: each maps the full parameter dict to the preset-governed quantities.
PRESETS = {
    "paper": lambda values: paper_preset(),
    "iso6336": iso6336_preset,
    "custom": custom_preset,
}
