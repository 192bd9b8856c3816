"""Command line: ``python -m harness <experiment> [options]``."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

DEFAULT_FMU = Path("dist") / "DoubleWormDrive.fmu"


class _Parser(argparse.ArgumentParser):
    """Bad arguments: one line on stderr and exit code 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def _cmd_demo(args) -> int:
    from harness.demo import format_results, run_demo

    results = run_demo(args.fmu)
    print(format_results(results))
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "demo.json").write_text(json.dumps(results, indent=2))
    return 0


def main(argv=None) -> int:
    parser = _Parser(prog="python -m harness", description=__doc__)
    parser.add_argument("--debug", action="store_true", help="show tracebacks")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    demo = sub.add_parser("demo", help="table-load reversal: lost motion of the conventional and double drives")
    demo.add_argument("--fmu", type=Path, default=DEFAULT_FMU, help=f"plant FMU (default {DEFAULT_FMU})")
    demo.add_argument("--out", type=Path, default=None, help="folder for demo.json (optional)")
    demo.set_defaults(func=_cmd_demo)
    args = parser.parse_args(argv)
    try:
        if hasattr(args, "fmu") and not args.fmu.is_file():
            raise FileNotFoundError(f"FMU not found: {args.fmu} (build it with: python build_fmu.py)")
        return args.func(args)
    except Exception as exc:  # noqa: BLE001 - the CLI reports every failure in one line
        if args.debug:
            raise
        print(f"python -m harness {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
