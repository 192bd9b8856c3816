"""The C kernel of the plant's stepping (``drive_kernel.c``) and the generator of its headers (:mod:`.generate`).

The C file follows :mod:`..equations`, :mod:`..elements`, :mod:`..friction`
and :mod:`..integrator` line for line; :mod:`..compiled` builds and loads it.
"""
