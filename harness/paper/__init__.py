"""The nonlinear-dynamics study of the paper, "Nonlinear Dynamic Characteristics of a Double Worm Gear Anti-Backlash Drive Mechanism", regenerated.

Its eq. (10) oscillator, Floquet analysis, steady-state classification, bifurcation, tables, report and plots
(Table 1, Figs. 4-6, Tables 3 and 4; docs/paper-reproduction.md).
"""
