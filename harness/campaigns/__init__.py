"""Campaigns of many co-simulations: cases, the sweep runner, tuning and its cost, report tables."""
