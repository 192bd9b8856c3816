"""The one variable record of both FMUs (double_worm_drive/variables.py) and the two tables built of it."""
from __future__ import annotations

import pytest

from double_worm_drive import controller_interface, signals
from double_worm_drive.variables import DISPLAY_UNITS, UNITS, Variable


@pytest.mark.parametrize("table", [signals.VARIABLES, controller_interface.VARIABLES], ids=["plant", "controller"])
def test_every_variable_has_one_record_with_a_declared_unit(table):
    names = [v.name for v in table]
    assert len(names) == len(set(names))
    for var in table:
        assert isinstance(var, Variable)
        assert var.fmi_unit in UNITS, var
        if var.display_unit:
            assert var.display_unit in DISPLAY_UNITS[var.fmi_unit], var


def test_variability_follows_the_causality_unless_named():
    assert Variable("a", "Real", 0.0, causality="input").variability == "continuous"
    assert Variable("b", "Integer", causality="output").variability == "discrete"
    assert Variable("c", "Real", causality="output").variability == "continuous"
    assert Variable("d", "Real", 1.0).variability == "fixed"
    assert Variable("e", "Real", causality="calculatedParameter").initial == "calculated"


def test_a_record_refuses_a_display_unit_of_another_unit_and_a_type_fmi_lacks():
    with pytest.raises(ValueError, match="display unit 'deg'"):
        Variable("x", "Real", 0.0, "m", display_unit="deg")
    with pytest.raises(ValueError, match="not FMI 2.0's"):
        Variable("x", "Float", 0.0)


def test_bounds_are_the_range_or_the_choices_and_none_for_strings():
    assert Variable("n", "Integer", 1, choices=(0, 1, 3)).bounds() == (0, 3)
    assert Variable("r", "Real", 1.0, low=0.0, low_open=True).bounds() == (0.0, None)
    assert Variable("s", "String", "a", choices=("a", "b")).bounds() == (None, None)


def test_the_description_styles_of_the_released_model_descriptions():
    var = Variable("g", "Real", 1.0, "m", low=0.0, description="A gap.", described_as="unit+range")
    assert var.fmi_description() == "[m] A gap. Range [0.0, inf)."
    assert Variable("k", "Integer", 0, description="Kind", described_as="unit").fmi_description() == "[1] Kind"
    assert Variable("o", "Real", description="Out", causality="output").fmi_description() == "Out"


def test_value_references_keep_their_released_order():
    """The parameters first (their index is the native setup's), the servo's parameters after the outputs."""
    plant = [v.causality for v in signals.VARIABLES]
    assert plant == sorted(plant, key=["parameter", "input", "output", "calculatedParameter"].index)
    controller = [v.name for v in controller_interface.VARIABLES]
    assert controller.index("controller.error") < controller.index("motorA.torqueLimit")
    assert controller[:len(controller_interface.PARAMETERS)] == [v.name for v in controller_interface.PARAMETERS]
