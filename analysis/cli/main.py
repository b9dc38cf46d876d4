"""The ``cpn`` command line.

Subcommands are registered by small modules, one each
(:mod:`analysis.cli.report` for ``cpn report``, :mod:`analysis.cli.simulate`
for ``cpn simulate``); each exposes ``register(subparsers)``, which adds its
parser and sets ``func`` to a function ``(args) -> exit code``.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from typing import Any

import cpn

__all__ = ["main", "build_parser", "EXIT_CODES", "EXIT_OK", "EXIT_FAILED", "EXIT_BAD_INPUT", "EXIT_PARTIAL",
           "EXIT_INTERRUPTED", "EXIT_INTERNAL"]

#: exit code: a complete result (a Full state space, a finished run) and every property holds
EXIT_OK = 0
#: exit code: a property fails (its counterexample is printed)
EXIT_FAILED = 1
#: exit code: bad input (the model, an option, a file): a one-line ``cpn: error: ...``
EXIT_BAD_INPUT = 2
#: exit code: a partial result (a stop option such as ``--max-nodes`` was hit)
EXIT_PARTIAL = 3
#: exit code: interrupted (Ctrl-C or SIGTERM); what was computed is reported, marked partial
EXIT_INTERRUPTED = 130
#: exit code: an internal error (a bug): the traceback is printed
EXIT_INTERNAL = 70

#: what each exit code of ``cpn`` means
EXIT_CODES = {
    EXIT_OK: "complete result (Full state space / finished run), every property holds",
    EXIT_FAILED: "a property fails (its counterexample is printed)",
    EXIT_BAD_INPUT: "bad input: the model, an option or a file (a one-line message, no traceback)",
    EXIT_PARTIAL: "partial result: a stop option was hit (--allow-partial accepts it)",
    EXIT_INTERRUPTED: "interrupted (Ctrl-C or SIGTERM); what was computed is reported as partial",
    EXIT_INTERNAL: "internal error (a bug): the traceback is printed",
}

_SUBCOMMANDS = ("analysis.cli.report", "analysis.cli.simulate", "analysis.cli.export")


def build_parser() -> argparse.ArgumentParser:
    """The ``cpn`` argument parser, with every subcommand that imports (``report``, ``simulate``, ``export``).

    Returns
    -------
    argparse.ArgumentParser
        Its epilog lists :data:`EXIT_CODES`.

    Examples
    --------
    >>> args = build_parser().parse_args(["report", "models.classic.simple_protocol:net"])
    >>> args.command, args.model
    ('report', 'models.classic.simple_protocol:net')
    """
    parser = argparse.ArgumentParser(
        prog="cpn",
        description="Hierarchical timed Coloured Petri Nets: state spaces, reports, simulation.",
        epilog="exit codes:\n" + "\n".join(f"  {code:<4} {text}" for code, text in EXIT_CODES.items()),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"cpn {cpn.__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in _SUBCOMMANDS:
        try:
            mod = importlib.import_module(name)
        except ImportError:
            continue
        mod.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run ``cpn`` with *argv*; return the exit code (see :data:`EXIT_CODES`)."""
    parser = build_parser()
    args = parser.parse_args(argv)  # a usage error exits 2 (argparse)
    if not getattr(args, "func", None):
        parser.print_help()
        return EXIT_OK
    previous = _terminate_as_interrupt()
    try:
        return int(args.func(args) or 0)
    except (cpn.CPNError, _robot_error()) as e:
        print(f"cpn: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:
        # the reader of our output went away (``cpn report ... | head``): no traceback;
        # point stdout at devnull so the interpreter's final flush does not fail again
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141  # 128 + SIGPIPE, as shells report it
    except OSError as e:
        # a file named on the command line that cannot be read or written
        name = f" {e.filename!r}" if e.filename is not None else ""
        print(f"cpn: error: {e.strerror or e}{':' + name if name else ''}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("cpn: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception:  # noqa: BLE001 -- the one place where a bug is reported as one
        import traceback

        traceback.print_exc()
        print(f"cpn: internal error (a bug in cpn {cpn.__version__}, not in your input): the traceback is above; "
              "please report it", file=sys.stderr)
        return EXIT_INTERNAL
    finally:
        _restore(previous)


def _robot_error() -> type:
    """:class:`robot.errors.RobotError` when robot is installed (a model's kinematics can raise it)."""
    try:
        from robot.errors import RobotError
    except ImportError:  # pragma: no cover - robot ships with cpn
        return cpn.CPNError
    return RobotError


def _terminate_as_interrupt() -> Any:
    """SIGTERM raises KeyboardInterrupt, so partial results are reported and
    temporary files removed as on Ctrl-C; returns the previous handler."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "SIGTERM"):
        return None

    def handler(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    try:
        return signal.signal(signal.SIGTERM, handler)
    except (ValueError, OSError):  # pragma: no cover - not the main interpreter
        return None


def _restore(previous: Any) -> None:
    import signal

    if previous is not None:
        signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
