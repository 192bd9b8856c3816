"""Unit factors of the reports: the one definition of each.

Everything inside the harness and the FMU is SI; reports give table angles
in arcsec, the unit rotary-table users read.
"""
import math

#: Arcseconds per radian, 180 * 3600 / pi.
ARCSEC_PER_RAD = 180.0 * 3600.0 / math.pi
