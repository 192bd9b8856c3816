"""10^6 communication steps without memory growth (issue: state and lifecycle).

The cheapest configuration that still runs the whole FMI path: the paper preset (soft mesh),
a rigid lossless worm stage and one internal RK4 step per 1 ms communication step, with a
torque that reverses every 0.5 s.  The resident set size is read from /proc after 10^5 steps
(everything allocated once is allocated by then) and at the end.  A leak of 16 bytes per step
would add 14 MB over the remaining 9 x 10^5 steps; the bound is 12 MB, generous against
allocator noise (a few MB) and still tight enough to catch any per-step leak of a Python object.
"""
import resource

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

STEPS = 1_000_000
WARM = 100_000
H = 1e-3


def _rss_bytes() -> int:
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * resource.getpagesize()


def test_a_million_steps_do_not_grow_memory(plant_fmu, tmp_path):
    md = read_model_description(str(plant_fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(plant_fmu), str(tmp_path / "x")),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="long")
    slave.instantiate()
    try:
        slave.setupExperiment(startTime=0.0)
        slave.setString([vr["preset"]], ["paper"])
        slave.setBoolean([vr["worm.rigid"]], [True])
        slave.setInteger([vr["drive.mode"]], [0])
        slave.setReal([vr["solver.internalStep"]], [H])
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        torque, angle = [vr["motorA.torque"]], [vr["table.angle"]]
        rss_warm = None
        for k in range(STEPS):
            if k % 500 == 0:
                slave.setReal(torque, [1.0 if (k // 500) % 2 else -1.0])
            slave.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
            if k == WARM:
                rss_warm = _rss_bytes()
        final = slave.getReal(angle)[0]
        growth = _rss_bytes() - rss_warm
        slave.terminate()
    finally:
        slave.fmi2FreeInstance(slave.component)
    assert final == final and abs(final) < 1e6  # finite
    assert growth < 12 * 2 ** 20, f"RSS grew by {growth / 2 ** 20:.1f} MB over {STEPS - WARM} steps"
