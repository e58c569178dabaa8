"""The ``eigenwalk`` command.

Each subcommand lives in a module of this package that defines ``NAME``, ``HELP``,
``add_arguments(parser)`` and ``run(args) -> int``; :data:`COMMANDS` lists them in the
order ``eigenwalk --help`` shows them. Errors from eigenwalk are printed as one line
(without a traceback unless ``--debug``) and give exit status 2.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import traceback
import warnings

# eigenwalk's matrices are small (a few hundred rows): on a machine with few cores a
# multi-threaded OpenBLAS spends its time waiting for its threads, and made learning from
# the 44 CMU training walks 14 times slower (32 s instead of 2.3 s) on the 2-core
# development machine. The command therefore runs BLAS on one thread unless the user has
# set the thread count. This must happen before numpy is first imported.
for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")
from collections.abc import Sequence
from functools import partial

from .._version import __version__
from ..errors import EigenwalkError

__all__ = ["main", "build_parser", "COMMANDS"]

#: Subcommand modules, in help order.
COMMANDS = ("demo", "learn", "fill", "render", "track", "evaluate", "check_posterior")


class _HelpFormatter(argparse.HelpFormatter):
    """Appends "(default: X)" to an optional argument's help unless the help already
    states its default (argparse's own formatter would state it twice)."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if ("default" in text.lower() or action.required or not action.option_strings
                or action.default is argparse.SUPPRESS):
            return text
        if action.default is None:
            return f"{text} (default: not set)"
        if action.default is False and action.nargs == 0:
            return f"{text} (default: off)"
        return f"{text} (default: %(default)s)"


def _available_commands():
    for module_name in COMMANDS:
        try:
            yield importlib.import_module(f"{__name__}.{module_name}")
        except ModuleNotFoundError as error:
            if error.name != f"{__name__}.{module_name}":
                raise


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``eigenwalk`` command, with every subcommand."""
    parser = argparse.ArgumentParser(
        prog="eigenwalk",
        description="Learn cyclic motion priors from motion capture and track people in video.",
        formatter_class=_HelpFormatter)
    parser.add_argument("--version", action="version", version=f"eigenwalk {__version__}")
    parser.add_argument("--debug", action="store_true",
                        help="show the full traceback when a command fails")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in _available_commands():
        sub = subparsers.add_parser(
            module.NAME, help=module.HELP, description=module.HELP,
            formatter_class=_HelpFormatter)
        module.add_arguments(sub)
        sub.set_defaults(_run=module.run)
    return parser


def _show_warning(command: str, message, category, filename, lineno, file=None,
                  line=None) -> None:
    """A warning as a command's line of its own: the source line and path of the code
    that warned (Python's default) mean nothing to a user of the command line."""
    kind = "" if category is UserWarning else f" ({category.__name__})"
    print(f"eigenwalk {command}: warning{kind}: {message}", file=file or sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``eigenwalk`` command line; returns the exit status.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name; None reads ``sys.argv``.
    """
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--debug" in argv[1:]:
        # argparse takes it before the command only: "eigenwalk learn ... --debug" was
        # "unrecognized arguments: --debug"
        argv.remove("--debug")
        argv.insert(0, "--debug")
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        with warnings.catch_warnings():
            if not args.debug:
                warnings.showwarning = partial(_show_warning, args.command)
            return int(args._run(args) or 0)
    except (EigenwalkError, OSError) as error:
        # --debug adds the traceback; the status stays (1 is check-posterior's "disagrees")
        if args.debug:
            traceback.print_exc()
        print(f"eigenwalk {args.command}: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except Exception:
        # A bug, not bad input: the traceback is shown, and the status is neither 1
        # (check-posterior's "disagrees") nor 2 (an input error).
        traceback.print_exc()
        print(f"eigenwalk {args.command}: internal error (a bug in eigenwalk; please "
              "report it with the traceback above)", file=sys.stderr)
        return 3


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
