"""The command line's help: plain text, run times in words, the invoked name, value defaults, one example each."""
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from harness.cli import build_parser, default_text, main, plain, program_name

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


#: A run time quoted as a figure ("about 30 s", "3 minutes", "0.2 s per"): the README's one timing table has those.
FIGURE_TIME = re.compile(r"\d\s*(s|ms|min|minutes?|seconds?)\b")


@pytest.mark.parametrize("sub", ["compare", "tune", "sweep", "paper", "iso230", "demo", "preload"])
def test_long_jobs_state_their_run_time_in_words(capsys, sub):
    description = " ".join(_help(capsys, [sub, "--help"]).split("\n\n")[1].split())
    assert re.search(r"\((seconds|minutes)\b|run time", description), description


@pytest.mark.parametrize("argv", [["--help"]] + [[sub, "--help"] for sub in SUBCOMMANDS])
def test_help_quotes_no_timing_figures(capsys, argv):
    text = " ".join(_help(capsys, argv).split())
    assert not FIGURE_TIME.findall(text), FIGURE_TIME.findall(text)


def test_usage_names_the_program_as_it_was_started(capsys, monkeypatch):
    assert program_name("/home/u/.venv/bin/double-worm-drive") == "double-worm-drive"
    assert program_name("C:/venv/Scripts/double-worm-drive.exe") == "double-worm-drive"
    assert program_name("/src/harness/__main__.py") == "python -m harness"
    monkeypatch.setattr(sys, "argv", ["/opt/venv/bin/double-worm-drive", "iso230", "--help"])
    text = _help(capsys, ["iso230", "--help"])
    assert text.startswith("usage: double-worm-drive iso230")
    assert "example:\n  double-worm-drive iso230 " in text
    monkeypatch.setattr(sys, "argv", ["/opt/venv/bin/double-worm-drive"])
    assert main(["iso230", "--runs", "1"]) == 2
    assert capsys.readouterr().err.startswith("double-worm-drive iso230: error: argument --runs")


@pytest.mark.parametrize("argv, program", [([sys.executable, "-m", "harness"], "python -m harness"),
                                           ([str(Path(sys.executable).with_name("double-worm-drive"))],
                                            "double-worm-drive")])
def test_usage_line_of_a_started_program(argv, program):
    if not Path(argv[0]).is_file():
        pytest.skip(f"{argv[0]} is not installed")
    done = subprocess.run(argv + ["reversal", "--help"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith(f"usage: {program} reversal")
    assert f"example:\n  {program} reversal " in done.stdout


@pytest.mark.parametrize("argv", [[sub, "--help"] for sub in SUBCOMMANDS])
def test_defaults_are_values_in_the_form_the_option_accepts(capsys, argv):
    text = " ".join(_help(capsys, argv).split())
    assert "(default: None)" not in text and "(default: False)" not in text
    assert not re.search(r"default: \[", text), text  # no Python list repr


def test_list_defaults_print_comma_separated(capsys):
    text = "".join(_help(capsys, ["tune", "--help"]).split())  # no blanks: the help wraps at hyphens
    assert "(default:single-b20,double-b20)" in text
    assert "(default:0,0.5,1,2,4,8)" in text
    demo = "".join(_help(capsys, ["demo", "--help"]).split())
    assert "(default:double,double-b20,double-ff-b20,ebias-b20,single-b20,single-b0)" in demo
    assert "(default:semi,full)" in demo
    assert default_text(["a", "b"]) == "a,b" and default_text([0.5, 1.0]) == "0.5,1"
    assert default_text(None) is None and default_text(False) is None and default_text(3) == "3"


def test_every_default_shown_parses_back_to_the_default(monkeypatch):
    monkeypatch.setattr("harness.cli.require_fmu", Path)  # --fmu's default need not be built for this
    for name, sub in build_parser()._subparsers._group_actions[0].choices.items():
        for action in sub._actions:
            shown = default_text(action.default) if action.option_strings else None
            if shown is None or action.type is None or action.nargs == 0:
                continue
            parsed = action.type(shown)
            expected = action.type(action.default) if isinstance(action.default, str) else action.default
            assert parsed == expected, (name, action.dest, shown)


@pytest.mark.parametrize("sub", SUBCOMMANDS)
def test_every_subcommand_help_has_one_example_that_parses(capsys, monkeypatch, sub):
    monkeypatch.setattr("harness.cli.require_fmu", Path)
    text = _help(capsys, [sub, "--help"])
    examples = re.findall(r"^example:\n  python -m harness (.+)$", text, flags=re.M)
    assert len(examples) == 1, text
    args = build_parser().parse_args(shlex.split(examples[0]))
    assert args.command == sub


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
