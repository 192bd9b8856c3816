"""Co-simulation harness for the DoubleWormDrive FMU (fmpy master, experiments, CLI)."""
from harness.cosim.master import Master, SimulationError

__all__ = ["Master", "SimulationError"]
