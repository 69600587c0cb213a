"""Command-line interface: ``railvti <command> [options]``.

Each subcommand lives in its own module of this package and exposes
``register(subparsers)`` (adds its parser) and ``run(args) -> int``. The CLI
is a thin layer over documented Python functions; library errors
(:class:`railvti.errors.RailvtiError`, :class:`railvti.fem.errors.FemError`) and
the machine's (``OSError``) become one line on stderr and exit code 2 (``--debug``:
the traceback). Ctrl-C (SIGINT) and SIGTERM become one line and
exit code 128 + the signal's number (130, 143); commands with ``--out`` write into a
temporary folder renamed into place at the end (:mod:`railvti.cli._outdir`), so an
interrupted run leaves nothing at ``--out``.

Building the parser imports every subcommand module, so ``register`` uses
argparse and plain data only (choice lists from :mod:`railvti.choices`); numpy,
scipy, matplotlib and the models are imported inside ``run``. ``railvti --help``
then starts in a few hundredths of a second; ``tests/test_cli_imports.py``
checks that it imports none of them.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import signal
import sys
import threading
from collections.abc import Sequence

from railvti.fem.errors import ConvergenceError, FemError, SolverError

from ..errors import RailvtiError
from ._common import name_options
from ._outdir import resume_hint

__all__ = ["main", "build_parser", "COMMANDS"]

#: subcommand modules, in the order ``railvti --help`` lists them
COMMANDS = (
    "params",
    "modes",
    "run",
    "paper",
    "envelope",
    "compare",
    "static",
    "receptance",
    "convergence",
    "irregularity",
    "mesh",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="railvti",
        description="Railway vehicle-track interaction on ballasted track (2D and 3D FE models).",
    )
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output")
    parser.add_argument(
        "--debug", action="store_true", help="show the traceback of an error instead of one line"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMANDS:
        module = importlib.import_module(f"{__name__}.{name}")
        p = module.register(sub)
        p.set_defaults(_run=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``railvti`` console script; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.WARNING - 10 * min(args.verbose, 2),
        format="%(levelname)s %(name)s: %(message)s",
    )
    # signal handlers belong to the main thread (main() may run in another, e.g. a
    # notebook's worker thread: there SIGTERM keeps its default)
    in_main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _terminate) if in_main else None
    try:
        return int(args._run(args) or 0)
    except (RailvtiError, FemError, SolverError, ConvergenceError, OSError) as exc:
        if args.debug:
            raise
        # an OSError (a full disk, a vanished folder) is the machine's, not railvti's
        what = (
            f"{type(exc).__name__}: {exc}"
            if isinstance(exc, OSError)
            else name_options(str(exc), args)
        )
        print(f"railvti {args.command}: error: {what}{resume_hint(exc)}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, Terminated) as exc:
        signum = signal.SIGTERM if isinstance(exc, Terminated) else signal.SIGINT
        if args.command == "envelope":
            after = "; the cases written so far are kept, run the same command to go on"
        elif completed := getattr(exc, "railvti_completed", None):
            after = f" as the run ended: it is complete in {completed}"
        elif resume_hint(exc):
            after = resume_hint(exc)
        elif getattr(args, "out", None) or getattr(args, "resume", None):
            after = "; nothing was written to --out"
        else:
            after = ""
        print(
            f"railvti {args.command}: interrupted ({signal.Signals(signum).name}){after}",
            file=sys.stderr,
        )
        return 128 + signum
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


class Terminated(BaseException):
    """SIGTERM (a cluster's or a service manager's stop), raised where the run is, so
    that it unwinds as an interrupt does: the output folder is removed half-written."""


def _terminate(signum, frame):
    raise Terminated


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
