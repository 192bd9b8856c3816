"""Co-simulation: the fmpy master, process and Dask backends of reused FMU instances, the FMU and SSP builds, the controller FMU's parameters, other importers."""
