"""Command line: ``python -m harness <command> [options]`` (or ``double-worm-drive <command>``).

Every experiment writes ``<out>/<experiment>.json`` (metrics and raw data)
and PNG plots to ``--out`` (default ``results/<experiment>/``); ``build``
writes the FMUs and the SSP.  This module only parses: every option is
checked by its argparse type, so bad arguments, a missing or broken FMU and
an unwritable output folder give a one-line message and exit code 2
(``--debug`` shows the traceback).  Ctrl-C gives one line (what was saved,
how to continue) and exit code 130.  The help shows docstring markup as
plain text (:func:`plain`).  The commands are :mod:`harness.commands`.
"""
from __future__ import annotations

import argparse
import math
import re
import sys
from pathlib import Path

from harness import commands
from harness.cosim.master import DEFAULT_FMU, require_fmu
from harness.experiments.registry import COMMANDS as EXPERIMENT_COMMANDS, Option
from harness.progress import design_notice, end_line
from harness.servo.defaults import (BASELINE_CONTROLLER, CONTROLLERS, LOOPS, QEC_AMPLITUDES, QEC_COMMISSION_FREQUENCY,
                                    QEC_SCORE_FREQUENCIES, QEC_TIMES)

#: The program's name when it cannot be told from how it was started (``python -m harness``).
PROG = "python -m harness"
#: The console script's name (pyproject.toml, ``[project.scripts]``).
SCRIPT = "double-worm-drive"
#: The paper whose mechanism and dynamic study the project reproduces.
PAPER_TITLE = "Nonlinear Dynamic Characteristics of a Double Worm Gear Anti-Backlash Drive Mechanism"
#: Exit code after Ctrl-C (128 + SIGINT, as a shell reports it).
INTERRUPTED = 130


class _Parser(argparse.ArgumentParser):
    """Bad arguments: one line on stderr and exit code 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


#: reStructuredText inline markup -> its text: roles (:func:`~a.b` -> b), ``literals``, `refs`, *emphasis*.
_RST = ((re.compile(r":[A-Za-z]+(?::[A-Za-z]+)?:`~([^`]*?)`"), lambda m: m.group(1).rsplit(".", 1)[-1]),
        (re.compile(r":[A-Za-z]+(?::[A-Za-z]+)?:`([^`]*?)`"), lambda m: m.group(1)),
        (re.compile(r"``([^`]+)``"), lambda m: m.group(1)),
        (re.compile(r"`([^`]+)`_?"), lambda m: m.group(1)),
        (re.compile(r"(?<![\w*])\*\*?(?=\S)([^*]+?)(?<=\S)\*?\*(?![\w*])"), lambda m: m.group(1)))


def plain(text: str) -> str:
    """``text`` without reStructuredText inline markup, for the terminal (help and descriptions)."""
    for pattern, repl in _RST:
        text = pattern.sub(repl, text)
    return text


def program_name(argv0: str | None = None) -> str:
    """The name the program was started by: ``double-worm-drive`` for the console script, else ``python -m harness``.

    ``argv0`` defaults to ``sys.argv[0]``: the script's path, or the path of
    ``harness/__main__.py`` under ``python -m harness`` (argparse would show ``__main__.py``).
    """
    name = Path(sys.argv[0] if argv0 is None else argv0).name
    if name.endswith((".exe", "-script.py")):  # Windows launchers of the console script
        name = name.rsplit(".exe", 1)[0].rsplit("-script.py", 1)[0]
    return name if name == SCRIPT else PROG


def default_text(value) -> str | None:
    """A default as the option accepts it (a list comma-separated), or None where there is no value to show."""
    if value is None or value is False or value is argparse.SUPPRESS:
        return None
    if isinstance(value, (list, tuple)):
        return ",".join(f"{v:g}" if isinstance(v, float) else str(v) for v in value)
    return str(value)


class _Help(argparse.RawDescriptionHelpFormatter):
    """Defaults that are values; the descriptions' line breaks kept; docstring markup as plain text.

    A default is shown only when it is a value: not for flags, and not for
    None, whose meaning the option's help states.  A list default is shown
    in the comma-separated form the option accepts.
    """

    def _format_text(self, text):
        """Plain text; a paragraph written as one long line is wrapped, other line breaks are kept."""
        import textwrap

        width = max(self._width - self._current_indent, 40)
        paragraphs = [p if "\n" in p.strip() else textwrap.fill(p.strip(), width) for p in plain(text).split("\n\n")]
        return super()._format_text("\n\n".join(paragraphs))

    def _get_help_string(self, action):
        text = plain(action.help or "")
        shown = default_text(action.default) if action.option_strings else None
        if shown is not None and "%(default)" not in text and "default" not in text:
            text += " (default: " + shown.replace("%", "%%") + ")"
        return text


# --------------------------------------------------------------------------- argument types
def _number(text: str, what: str, ok, rule: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
    if not math.isfinite(v) or not ok(v):
        raise argparse.ArgumentTypeError(f"expected {what} ({rule}), got {text!r}")
    return v


def _csv(values) -> str:
    """A default of a :func:`number_list` option, written from its one definition."""
    return ",".join(f"{v:g}" for v in values)


def positive(text: str) -> float:
    """A finite number > 0."""
    return _number(text, "a positive number", lambda v: v > 0, "finite, > 0")


def non_negative(text: str) -> float:
    """A finite number >= 0."""
    return _number(text, "a non-negative number", lambda v: v >= 0, "finite, >= 0")


def finite(text: str) -> float:
    """Any finite number."""
    return _number(text, "a finite number", lambda v: True, "finite")


def at_least(n: int):
    """An integer >= ``n``."""
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer >= {n}, got {text!r}") from None
        if v < n:
            raise argparse.ArgumentTypeError(f"expected an integer >= {n}, got {text!r}")
        return v
    parse.__name__ = f"integer >= {n}"
    return parse


def number_list(check=finite):
    """Comma-separated numbers, each checked by ``check``; at least one."""
    def parse(text: str) -> list[float]:
        values = [check(v) for v in text.split(",") if v.strip()]
        if not values:
            raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}")
        return values
    return parse


def angles(text: str) -> list[float]:
    """Comma-separated finite angles in degrees -> radians."""
    return [math.radians(v) for v in number_list(finite)(text)]


def names(choices):
    """Comma-separated names from ``choices``; at least one."""
    def parse(text: str) -> list[str]:
        found = [v.strip() for v in text.split(",") if v.strip()]
        bad = [n for n in found if n not in choices]
        if bad or not found:
            raise argparse.ArgumentTypeError(f"expected names from {', '.join(choices)}, got {text!r}")
        return found
    return parse


def param_item(text: str) -> tuple[str, object]:
    """``NAME=VALUE``: a number, true/false, or a string."""
    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    v = value.strip()
    if v.lower() in ("true", "false"):
        return name.strip(), v.lower() == "true"
    try:
        number = float(v)
    except ValueError:
        return name.strip(), v
    if not math.isfinite(number):
        raise argparse.ArgumentTypeError(f"expected a finite value for {name.strip()}, got {v!r}")
    return name.strip(), number


#: The argument types an experiment's option names (:attr:`harness.experiments.registry.Option.kind`).
ARGUMENT_TYPES = {"positive": positive, "non_negative": non_negative, "finite": finite, "angles": angles}


def argument_type(option: Option):
    """The argparse type of an experiment's option: its kind's parser, with its bound (None for a choice)."""
    if option.kind == "choice":
        return None
    if option.kind == "count":
        return at_least(option.minimum)
    if option.kind == "numbers":
        return number_list(ARGUMENT_TYPES[option.item])
    return ARGUMENT_TYPES[option.kind]


def fmu_file(text: str) -> Path:
    """An existing FMU file (the message says how to build the default one)."""
    try:
        return require_fmu(Path(text))
    except FileNotFoundError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


# --------------------------------------------------------------------------- Ctrl-C
def _inside_fmu_call(frame) -> bool:
    """True if ``frame`` runs inside an FMI call: fmpy's wrappers or the Python FMU code they call, or the
    compiled servo loop, which calls the plant FMU from C (its Python frames have no fmpy caller)."""
    import fmpy

    compiled = sys.modules.get("harness.servo.compiled_servo")
    if compiled is not None and compiled.inside_fmu_call():
        return True
    root = str(Path(fmpy.__file__).parent)
    while frame is not None:
        if frame.f_code.co_filename.startswith(root):
            return True
        frame = frame.f_back
    return False


def _on_sigint(signum, frame) -> None:
    """Ctrl-C: ``KeyboardInterrupt`` in harness code, never inside an FMI call.

    A pythonfmu FMU runs its Python code in this thread; an exception raised
    there makes the instance fail fatally (and the process crash at exit).
    Inside such a call the interrupt is delivered again 10 ms later, until
    the call has returned.
    """
    if _inside_fmu_call(frame):
        import _thread
        import threading

        threading.Timer(0.01, _thread.interrupt_main).start()
        return
    raise KeyboardInterrupt


def _install_sigint():
    """Install :func:`_on_sigint`; returns the previous handler (None outside the main thread)."""
    import signal

    try:
        return signal.signal(signal.SIGINT, _on_sigint)
    except ValueError:  # not the main thread: leave Ctrl-C as it is
        return None


# --------------------------------------------------------------------------- the parser
#: One example per subcommand, printed under its --help after the program's name and the subcommand.
EXAMPLES = {
    "build": "--out dist",
    "demo": "--jobs 2",
    **{entry.name: entry.example for entry in EXPERIMENT_COMMANDS},
    "compare": "--short --drives double,single-b20 --jobs 2",
    "sweep": "examples/sweep_backlash_gains.toml --jobs 2",
    "tune": "--drives double-b20 --map --jobs 2",
    "paper": "--reduced",
}


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    """The CLI's parser: every subcommand and its validated options.

    ``prog`` (default :func:`program_name`) is the name in the usage lines,
    the messages and each subcommand's example (:data:`EXAMPLES`).
    """
    from harness.experiments.matrix import DEMO_DRIVES, MATRIX_DRIVES
    from harness.servo.drives import DRIVES

    prog = prog or program_name()
    parser = _Parser(prog=prog, description="The double worm-gear rotary-table drive: FMU builds, closed-loop "
                     "experiments, the comparison matrix, sweeps, tuning and the paper study. Every command "
                     "writes JSON and PNG figures to --out; bad arguments exit with code 2.",
                     formatter_class=_Help, allow_abbrev=False)
    parser.add_argument("--debug", action="store_true", help="show tracebacks")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def command(name, help_text, func, fmu=True, out=True, details=""):
        description = f"{help_text}\n\n{details}" if details else help_text
        p = sub.add_parser(name, help=help_text, description=description, formatter_class=_Help, allow_abbrev=False,
                           epilog=f"example:\n  {prog} {name} {EXAMPLES[name]}".rstrip())
        if fmu:
            p.add_argument("--fmu", type=fmu_file, default=str(DEFAULT_FMU), help="plant FMU")
        if out:
            p.add_argument("--out", type=Path, default=None, help=f"output folder (default: results/{name}/)")
        p.set_defaults(func=func)
        return p

    def matrix_args(p, default_jobs, drives=MATRIX_DRIVES):
        p.add_argument("--drives", type=names(list(DRIVES)), default=list(drives),
                       help="comma-separated drives")
        p.add_argument("--loops", type=names(list(LOOPS)), default=list(LOOPS), help="comma-separated loops")
        p.add_argument("--jobs", type=at_least(1), default=default_jobs, help="worker processes")

    def drive_args(p):
        p.add_argument("--drive", choices=list(DRIVES), default="double", help="drive configuration")
        p.add_argument("--loop", choices=list(LOOPS), default="semi",
                       help="semi-closed (motor encoder) or fully closed (table encoder)")
        p.add_argument("--controller", choices=list(CONTROLLERS), default=None,
                       help="industrial: the CNC servo at its 125 us clock (default, both loops); pid or "
                            "cascade: release 0.2's 1 kHz baselines")
        p.add_argument("--torque-limit", type=positive, default=20.0,
                       help="peak torque [N.m] of each motor (industrial) or of the total demand (baselines)")
        p.add_argument("--tension", type=non_negative, default=0.0,
                       help="electrical tension [N.m] of a two-motor drive under the industrial servo (840D TE3, "
                            "an option): +T on motor A, -T on motor B")

    b = command("build", "build DoubleWormDrive.fmu, PositionController.fmu and RotaryTableLoop.ssp from the "
                         "installed package: the pythonfmu ones in OUT, the native C ones in OUT/native "
                         "(seconds)", commands.cmd_build, fmu=False, out=False)
    b.add_argument("--out", type=Path, default=commands.DEFAULT_BUILD_OUT, help="output folder")

    demo = command("demo", "table-load reversal and the short comparison matrix (seconds)",
                   commands.cmd_demo)
    matrix_args(demo, 2, DEMO_DRIVES)

    for entry in EXPERIMENT_COMMANDS:
        p = command(entry.name, entry.summary, getattr(commands, entry.command))
        if entry.closed_loop:
            drive_args(p)
        for option in entry.options:
            p.add_argument(option.flag, type=argument_type(option), default=option.default, help=option.help,
                           choices=list(option.choices) if option.choices else None)

    cmp_ = command("compare", "comparison matrix: drives x loops, lost motion, reversal, ISO 230-2 "
                              "(minutes for the full matrix)", commands.cmd_compare,
                   details="Ctrl-C writes compare.json and compare.md with the cells that finished.")
    matrix_args(cmp_, 1)
    cmp_.add_argument("--short", action="store_true", help="short matrix (the demo's): no ISO 230-2")
    cmp_.add_argument("--controllers", type=names(list(CONTROLLERS)), default=None,
                      help="comma-separated servos, each a set of rows (default: industrial); "
                           "pid,cascade,industrial adds the 1 kHz baselines")

    swp = command("sweep", "run the cases of a TOML file (grid or list) locally or on Dask; one table "
                           "(run time: the sum of its cases)", commands.cmd_sweep,
                  details="The whole file is checked before any case runs: a bad case is a one-line error naming "
                          "the case and the key, and nothing runs. Run time: the co-simulation of each case's "
                          "simulated time plus seconds per gain design, divided by --jobs. "
                          "Ctrl-C saves the table of the finished cases; --resume runs only the rest.")
    swp.add_argument("cases", type=Path, help="TOML case file ([base], [grid], [[case]])")
    swp.add_argument("--jobs", type=at_least(1), default=1, help="local worker processes")
    swp.add_argument("--scheduler", default=None,
                     help="Dask scheduler address, e.g. tcp://host:8786 (default: --jobs local processes)")
    swp.add_argument("--resume", action="store_true", help="skip the cases already in <out>/sweep.jsonl")

    tun = command("tune", "linear design, co-simulation refinement and the limit-cycle map of the gains (minutes)",
                  commands.cmd_tune,
                  details="Ctrl-C saves the table of the finished grid cases (<out>/<drive>/refine or map); "
                          "--resume runs only the rest.")
    tun.add_argument("--drives", type=names(list(DRIVES)), default=["single-b20", "double-b20"],
                     help="comma-separated drives")
    tun.add_argument("--loop", choices=list(LOOPS), default="full", help="loop to tune")
    tun.add_argument("--controller", choices=["pid", "cascade"], default=None,
                     help="baseline to tune (default: " +
                          ", ".join(f"{c} {lp}-closed" for lp, c in BASELINE_CONTROLLER.items()) + ")")
    tun.add_argument("--method", choices=["grid", "nelder-mead"], default="grid", help="refinement search")
    tun.add_argument("--scales", type=number_list(positive), default="0.5,1,2", help="Kp scales of the grid")
    tun.add_argument("--ki-scales", type=number_list(positive), default="0.5,1,2", help="Ki scales of the grid")
    tun.add_argument("--max-runs", type=at_least(3), default=16, help="co-simulations for nelder-mead")
    tun.add_argument("--iso-targets", type=at_least(1), default=3,
                     help="targets of the abridged ISO 230-2 cycle in the cost")
    tun.add_argument("--iso-runs", type=at_least(2), default=2, help="runs of the abridged ISO 230-2 cycle")
    tun.add_argument("--map", action="store_true", help="also map limit cycles over (Kp, Ki)")
    tun.add_argument("--map-kp", type=number_list(positive), default="0.5,0.75,1,1.5,2,3", help="Kp scales of the map")
    tun.add_argument("--map-ki", type=number_list(non_negative), default="0,0.5,1,2,4,8", help="Ki scales of the map")
    tun.add_argument("--param", type=param_item, action="append", help="FMU parameter override NAME=VALUE (repeatable; default: none)")
    tun.add_argument("--jobs", type=at_least(1), default=1, help="local worker processes")
    tun.add_argument("--scheduler", default=None, help="Dask scheduler address (default: --jobs local processes)")
    tun.add_argument("--resume", action="store_true", help="skip cases already in the output's sweep.jsonl files")
    tun.add_argument("--qec", action="store_true",
                     help="instead: commission the industrial servo's quadrant-error compensation on sine reversals "
                          "at one reversal acceleration (--qec-frequency) and score it at others (--qec-score); "
                          "writes qec.json and qec.md")
    tun.add_argument("--qec-amplitudes", type=number_list(non_negative), default=_csv(QEC_AMPLITUDES),
                     help="injections into the speed set point [rad/s at the table] of the grid (0: none)")
    tun.add_argument("--qec-times", type=number_list(positive), default=_csv(QEC_TIMES),
                     help="decay times of the grid [s]")
    tun.add_argument("--qec-frequency", type=positive, default=QEC_COMMISSION_FREQUENCY,
                     help="commissioning sine frequency [Hz] (amplitude 0.5 deg)")
    tun.add_argument("--qec-score", type=number_list(positive), default=_csv(QEC_SCORE_FREQUENCIES),
                     help="frequencies [Hz] the commissioned compensation is scored at")

    pap = command("paper", "the paper's dynamic study regenerated, with Floquet, Lyapunov and rattle analysis "
                           "(minutes; --reduced: seconds)", commands.cmd_paper, fmu=False,
                  details=f'The paper: "{PAPER_TITLE}". This regenerates its Table 1, Figs. 4-6 and Tables 3 and 4 '
                          "(eq. 10) with a verdict on each (docs/paper-reproduction.md).")
    pap.add_argument("--reduced", action="store_true", help="coarse grids; the test runs this")
    return parser


def main(argv=None) -> int:
    """Run one command; 0 on success, 1 when a matrix or sweep has failed rows, 2 on an error, 130 on Ctrl-C.

    Messages start with the name the program was started by (:func:`program_name`).

    Gain designs that are not cached announce themselves on stderr
    (:func:`harness.progress.design_notice`) while the command runs.
    """
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        args.prog = parser.prog
    except SystemExit as exc:  # --help (0) or a bad argument (2, its one line already printed)
        return int(exc.code or 0)
    except KeyboardInterrupt:  # Ctrl-C while the imports load
        print(f"{program_name()}: interrupted", file=sys.stderr)
        return INTERRUPTED
    from harness.servo import drives

    hook, drives.design_hook = drives.design_hook, design_notice
    sigint = _install_sigint()
    try:
        return args.func(args)
    except KeyboardInterrupt as exc:  # Ctrl-C: one line (what was saved, how to continue) and 130
        if args.debug:
            raise
        if argv is None and sigint is not None:  # a program about to exit: a second Ctrl-C must not kill it
            import signal

            sigint = signal.SIG_IGN  # also through the interpreter's exit (the finally below keeps it)
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        end_line()
        text = " ".join(str(exc).split()) or "interrupted"
        print(f"{args.prog} {args.command}: {text}", file=sys.stderr)
        return INTERRUPTED
    except Exception as exc:  # noqa: BLE001 - the CLI reports every failure in one line
        if args.debug:
            raise
        end_line()
        text = " ".join(str(exc).split())
        print(f"{args.prog} {args.command}: error: {text}", file=sys.stderr)
        return 2
    finally:
        drives.design_hook = hook
        if sigint is not None:
            import signal

            signal.signal(signal.SIGINT, sigint)
