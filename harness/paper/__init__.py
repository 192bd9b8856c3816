"""The paper's nonlinear-dynamics study: the eq. (10) oscillator, Floquet, steady-state classification, bifurcation, tables, report, plots."""
