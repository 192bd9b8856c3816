"""harness.fmu_build.toolchain: the one C compiler caller, and the message a machine without one gets.

The README's Prerequisites quote that message for a newcomer without a compiler; this keeps the quote true.
"""
from pathlib import Path

import pytest

from harness.fmu_build import toolchain

README = Path(__file__).resolve().parents[3] / "README.md"


def _no_compiler(monkeypatch, tmp_path):
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))  # an empty folder: no cc, no gcc


def test_without_a_compiler_the_error_names_both_and_cc(monkeypatch, tmp_path):
    _no_compiler(monkeypatch, tmp_path)
    with pytest.raises(toolchain.CompilerNotFound, match=r"cc and gcc not found \(set \$CC\)"):
        toolchain.compiler()


def test_the_readme_quotes_the_message_the_build_prints(monkeypatch, tmp_path):
    if not README.is_file():
        pytest.skip("no README.md beside the tests")
    _no_compiler(monkeypatch, tmp_path)
    with pytest.raises(toolchain.CompilerNotFound) as caught:
        toolchain.compiler()
    assert f"`error: {caught.value}`" in README.read_text(encoding="utf-8").replace("\n", " ")


def test_a_cc_that_does_not_exist_is_named(monkeypatch, tmp_path):
    monkeypatch.setenv("CC", "no-such-compiler-here")
    with pytest.raises(toolchain.CompilerNotFound, match="no-such-compiler-here"):
        toolchain.compiler()
