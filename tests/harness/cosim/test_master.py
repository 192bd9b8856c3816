"""FMU state and lifecycle: reset reproducibility, independent instances, state in a fresh instance."""
import math

import numpy as np

from harness.cosim.master import Master

NAMES = ["table.angle", "motorA.angle", "meshA.force", "meshB.force", "preload.force"]


def profile(scale):
    return lambda t, y: {"motorA.torque": scale * math.sin(40 * t), "motorB.torque": -0.5 * scale,
                         "table.loadTorque": 30.0 * scale if t > 0.01 else 0.0}


def test_reset_then_rerun_is_bit_identical(plant_fmu):
    with Master(plant_fmu) as master:
        first = master.run(0.03, 1e-3, profile(1.0), parameters={"mesh.backlash": 5e-6})
        second = master.run(0.03, 1e-3, profile(1.0), parameters={"mesh.backlash": 5e-6})
    for name in first.dtype.names:
        assert np.array_equal(first[name], second[name]), name


def test_two_instances_stepped_interleaved_equal_their_solo_runs(plant_fmu):
    with Master(plant_fmu, "solo") as solo:
        ref_a = solo.run(0.02, 1e-3, profile(1.0))
        ref_b = solo.run(0.02, 1e-3, profile(-2.0), parameters={"drive.mode": 0})
    with Master(plant_fmu, "a") as ma, Master(plant_fmu, "b") as mb:
        sa, sb = ma._slave, mb._slave
        for s, params, m in ((sa, {}, ma), (sb, {"drive.mode": 0}, mb)):
            s.setupExperiment(startTime=0.0)
            m.set(params)
            s.enterInitializationMode()
            s.exitInitializationMode()
        rows_a, rows_b = [ma.get(NAMES)], [mb.get(NAMES)]
        for k in range(20):
            t = k * 1e-3
            for m, rows, prof in ((ma, rows_a, profile(1.0)), (mb, rows_b, profile(-2.0))):
                m.set(prof(t, None))
                m._slave.doStep(t, 1e-3)
                rows.append(m.get(NAMES))
        sa.terminate()
        sb.terminate()
    for name in NAMES:
        assert [r[name] for r in rows_a] == list(ref_a[name]), name
        assert [r[name] for r in rows_b] == list(ref_b[name]), name


def test_serialized_state_continues_identically_in_a_fresh_instance(plant_fmu):
    def start(master):
        s = master._slave
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        return s

    def run_on(master, s, k0, n):
        rows = []
        for k in range(k0, k0 + n):
            master.set(profile(1.0)(k * 1e-3, None))
            s.doStep(k * 1e-3, 1e-3)
            rows.append(master.get(NAMES))
        return rows

    with Master(plant_fmu, "one") as m1:
        s1 = start(m1)
        run_on(m1, s1, 0, 10)
        blob = s1.serializeFMUstate(s1.getFMUstate())
        expected = run_on(m1, s1, 10, 10)
        s1.terminate()
    with Master(plant_fmu, "two") as m2:
        s2 = start(m2)
        s2.setFMUstate(s2.deSerializeFMUstate(bytes(blob)))
        got = run_on(m2, s2, 10, 10)
        s2.terminate()
    assert got == expected
