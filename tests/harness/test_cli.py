"""The command line's help: plain text (no reStructuredText markup), and the run time of every long job."""
import re

import pytest

from harness.cli import build_parser, main, plain

SUBCOMMANDS = sorted(build_parser()._subparsers._group_actions[0].choices)
#: Inline reStructuredText: roles (:func:`x`), ``literals``, `references`, *emphasis* / **strong**.
RST = re.compile(r":[A-Za-z]+(?::[A-Za-z]+)?:`|``|`[^`\s][^`]*`|(?<![\w*])\*\*?[^\s*][^*]*\*\*?(?![\w*])")


def _help(capsys, argv) -> str:
    assert main(argv) == 0
    return capsys.readouterr().out


def test_every_subcommand_has_help():
    assert {"build", "demo", "lost-motion", "iso230", "reversal", "preload", "compare", "sweep", "tune",
            "paper"} <= set(SUBCOMMANDS)


@pytest.mark.parametrize("argv", [["--help"]] + [[sub, "--help"] for sub in SUBCOMMANDS])
def test_help_prints_no_rst_markup(capsys, argv):
    text = _help(capsys, argv)
    assert text.startswith("usage: python -m harness")
    assert not RST.findall(text), RST.findall(text)


@pytest.mark.parametrize("sub", ["compare", "tune", "sweep", "paper", "iso230", "demo", "preload"])
def test_long_jobs_state_their_run_time(capsys, sub):
    description = _help(capsys, [sub, "--help"]).split("\n\n")[1]
    assert re.search(r"(about \d+ (s|minutes?)\b|run time)", " ".join(description.split())), description


def test_plain_converts_docstring_markup_for_the_terminal():
    raw = ("see :func:`~harness.progress.design_notice`, :mod:`harness.commands` and "
           ":py:class:`Case`; ``--out`` is `the folder`_; *not* 2*3*4 nor **strong**; %(default)s")
    for markup in (":func:`~a.b`", ":py:class:`C`", "``--out``", "`ref`_", "*emphasis*", "**strong**"):
        assert RST.search(f"x {markup} y"), markup  # the help check would catch each of them
    text = plain(raw)
    assert text == ("see design_notice, harness.commands and Case; --out is the folder; not 2*3*4 nor strong; "
                    "%(default)s")
    assert not RST.findall(text)


@pytest.mark.parametrize("amplitude, match", [("1e308", "outside the table's travel"),
                                              ("100", "exceeds the drive's top speed")])
def test_a_reversal_the_drive_cannot_follow_is_one_line_and_exit_2(plant_fmu, tmp_path, capsys, amplitude, match):
    """issue 21: --amplitude 1e308 reported inf with 8 warning lines; the physics bounds it (travel, top speed)."""
    from harness.cli import main

    out = tmp_path / "rev"
    assert main(["reversal", "--fmu", str(plant_fmu), "--amplitude", amplitude, "--out", str(out)]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and match in err[0], err
    assert not out.exists()
