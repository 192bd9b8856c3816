"""The one escaper of generated C (harness/fmu_build/codegen.py)."""
from __future__ import annotations

import pytest

from harness.fmu_build.codegen import c_comment, c_double, c_string, macro_name, unique_macros


def test_c_strings_escape_quotes_backslashes_and_non_ascii_bytes():
    assert c_string('say "a\\b"') == '"say \\"a\\\\b\\""'
    assert c_string("\u00b5m") == '"\\302\\265m"'   # UTF-8 bytes of the micro sign, in octal
    assert c_string("tab\there") == '"tab\\011here"'
    assert c_string(None) == "NULL"


def test_a_comment_cannot_be_closed_by_its_text():
    assert "*/" not in c_comment("a */ b")


def test_doubles_round_trip_and_non_finite_values_are_refused():
    for x in (0.1, 1e-300, 2.0 ** 0.5, -0.0):
        assert float(c_double(x)) == x
    with pytest.raises(ValueError, match="non-finite"):
        c_double(float("nan"))


def test_macro_names_and_their_collisions():
    assert macro_name("wormA.frictionForce") == "WORM_A_FRICTION_FORCE"
    assert unique_macros("P_", ["a.b", "c"]) == ["P_A_B", "P_C"]
    with pytest.raises(ValueError, match="same C macro"):
        unique_macros("P_", ["a.b", "a_b"])


def test_a_generator_command_line_writes_its_headers_or_gives_its_usage(tmp_path, capsys):
    from harness.fmu_build import kernel_headers, setup_headers

    assert kernel_headers.main([str(tmp_path)]) == 0 and setup_headers.main([str(tmp_path)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["drive_constants.h", "drive_parameters.h",
                                                         "drive_setup_values.h"]
    assert setup_headers.main([]) == 2
    assert "usage: python -m harness.fmu_build.setup_headers OUT_DIR" in capsys.readouterr().err
