"""The native FMUs' C variable tables come from the variable records (harness/fmu_build/variable_tables.py)."""
from __future__ import annotations

import re

from double_worm_drive import controller_interface, signals
from harness.fmu_build.variable_tables import controller_header, controller_variables, plant_header, plant_variables


def _table_rows(header: str) -> list[tuple[int, str]]:
    return [(int(vr), name) for vr, name in re.findall(r'\{\.vr = (\d+), \.name = "([^"]+)"', header)]


def test_the_controller_table_is_the_records_in_value_reference_order():
    expected = list(enumerate(v.name for v in controller_interface.VARIABLES))
    assert _table_rows(controller_header()) == expected
    rows = {r["name"]: r for r in controller_variables()}
    for var in controller_interface.VARIABLES:
        assert (rows[var.name]["unit"], rows[var.name]["min"], rows[var.name]["exclusive"]) == (
            var.unit, var.low, var.low_open)


def test_the_plant_table_is_the_records_in_value_reference_order():
    expected = list(enumerate(v.name for v in signals.VARIABLES))
    assert _table_rows(plant_header()) == expected
    for row, var in zip(plant_variables(), signals.VARIABLES):
        assert row["causality"] == var.causality and row["variability"] == var.variability
