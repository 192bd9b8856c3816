"""What Python and the C kernel of the plant's stepping (``c/drive_kernel.c``) share at run time: :mod:`.interface`.

The C file follows :mod:`..equations`, :mod:`..elements`, :mod:`..friction`
and :mod:`..integrator` line for line; :mod:`..compiled` loads it.  Its
headers are generated at build time by ``harness.fmu_build.kernel_headers``.
"""
