"""Item 3: natural frequencies from free vibration (FFT) against a numpy eigen-analysis.

The reference is the linearised mass and stiffness matrices written here
from the equations in docs/model.md (not the model's own stiffness_matrix):
rigid contacts on both gear meshes, constant mesh stiffness k_m, worm meshes
k_w, axial supports k_ax, preload spring k_p and the stick springs of the
worm and table friction (small vibration never reaches the friction limit).
"""
import math

import numpy as np
import pytest

from tests.double_worm_drive.runs import SMOOTH_MESH, UNDAMPED
from double_worm_drive.model import DriveModel


def reference_frequencies(model, mode):
    """sqrt of the eigenvalues of M^-1 K, rad/s, coordinates [th2, (phi, z, thp) per chain].

    The worm friction stick spring acts only with a normal force: with the
    preload (mode 1) the worms are pressed on the wheels and stick.  The
    unloaded single drive (mode 0) has a worm-mesh force that vibrates about
    zero, so its friction would stick and slip (not linear): that case runs
    with worm friction off, and its worm floats axially.
    """
    p = model.params
    r1, r2 = model.constants.r1, model.constants.r2
    i_w, rwh, lam = p["worm.ratio"], p["worm.wheelRadius"], p["worm.leadAngle"]
    a = rwh / i_w
    r_w = a / math.tan(lam)
    masses = [p["table.inertia"]]
    n_chain = 2 if mode == 1 else 1
    for _ in range(n_chain):
        masses += [p["motor.inertia"], p["worm.axialMass"], p["gear.pinionInertia"] + p["worm.wheelInertia"]]
    n = len(masses)
    K = np.zeros((n, n))

    def spring(k, entries):
        g = np.zeros(n)
        for i, v in entries:
            g[i] = v
        K[:] += k * np.outer(g, g)

    spring(p["table.frictionStiffness"], [(0, 1.0)])
    for c in range(n_chain):
        phi, z, thp = 1 + 3 * c, 2 + 3 * c, 3 + 3 * c
        spring(model.constants.k_m, [(thp, r1), (0, -r2)])
        spring(p["worm.meshStiffness"], [(phi, a), (z, 1.0), (thp, -rwh)])
        spring(p["worm.axialStiffness"], [(z, 1.0)])
        if mode == 1:
            spring(p["worm.frictionStiffness"], [(phi, r_w * math.cos(lam)), (z, -math.sin(lam)),
                                                 (thp, math.sin(lam) * rwh)])
    if mode == 1:
        spring(p["preload.stiffness"], [(2, 1.0), (5, -1.0)])
    lam_ = np.linalg.eigvals(np.linalg.solve(np.diag(masses), K))
    return np.sort(np.sqrt(lam_.real))


def spectral_peaks(t, signals, rel_threshold=1e-5):
    """Peak frequencies [rad/s] of the summed normalised Hann-windowed power spectra."""
    dt = t[1] - t[0]
    win = np.hanning(len(t))
    power = np.zeros(len(t) // 2 + 1)
    for s in signals:
        s = s - s.mean()
        spec = np.abs(np.fft.rfft(s * win)) ** 2
        power += spec / spec.max()
    freqs = np.fft.rfftfreq(len(t), dt) * 2 * np.pi
    peaks = []
    for k in range(3, len(power) - 3):
        if power[k] == power[k - 3:k + 4].max() and power[k] > rel_threshold * power.max():
            a, b, c = np.log(power[k - 1:k + 2])
            shift = 0.5 * (a - c) / (a - 2 * b + c)  # parabolic interpolation on the log spectrum
            peaks.append(freqs[k] + shift * (freqs[1] - freqs[0]))
    return np.array(peaks)


@pytest.mark.parametrize("mode", [1, 0])
def test_free_vibration_frequencies_match_eigen_analysis(mode):
    # mode 0 runs without worm friction (see reference_frequencies) and without the gear-mesh gap,
    # in which the unloaded conventional drive would rest with its mesh open
    worm = {} if mode == 1 else {"worm.frictionCoefficient": 0.0, "worm.staticFrictionCoefficient": 0.0,
                                 "mesh.backlash": 0.0}
    model = DriveModel({**SMOOTH_MESH, **UNDAMPED, **worm, "drive.mode": mode, "table.viscousDamping": 0.0})
    rng = np.random.default_rng(42)
    # small random velocities: every mode is excited, no contact opens, no friction slips
    x = model.state
    for k, m in enumerate(model.constants.masses):
        x[2 * k + 1] += 1e-7 * rng.standard_normal() / math.sqrt(m)
    model.state = x
    step, n = 1e-4, 10000
    rec = np.empty((n, model.layout.n_coords))
    for i in range(n):
        model.advance(step)
        rec[i] = model.state[1::2]
    t = np.arange(1, n + 1) * step
    peaks = spectral_peaks(t, rec.T)
    expected = reference_frequencies(model, mode)
    for w in expected:
        nearest = peaks[np.argmin(np.abs(peaks - w))]
        assert abs(nearest - w) / w < 5e-3, (w, nearest, peaks)
    for w in peaks:
        nearest = expected[np.argmin(np.abs(expected - w))]
        assert abs(nearest - w) / nearest < 5e-3, ("spurious peak", w, expected)
    if mode == 1:
        assert model.outputs()["meshA.contact"] == 1 and model.outputs()["meshB.contact"] == -1
    # the model's own linearisation (used by the step rule) agrees with the independent one
    assert np.allclose(model.natural_frequencies(), expected, rtol=1e-9)
