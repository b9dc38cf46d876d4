"""What the subcommands of ``cpn`` share: the MODEL and ``--param`` arguments, and option types."""

from __future__ import annotations

import argparse

__all__ = ["add_model_arguments", "count_option", "seconds_option", "MAX_COUNT", "MODEL_FORMS"]

#: the forms a MODEL argument takes
MODEL_FORMS = "pkg.module:attr, file.py[:attr], file.pnml or file.cpn"


def add_model_arguments(p: argparse.ArgumentParser) -> None:
    """Add the positional MODEL and the repeatable ``--param NAME=VALUE`` to subcommand parser *p*."""
    p.add_argument("model", metavar="MODEL", help=MODEL_FORMS)
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="parameter for a model function (repeatable; values are Python literals)")


#: the largest node or arc limit: no state space comes near it, and the compiled backend counts in int64
MAX_COUNT = 2**62


def count_option(text: str) -> int:
    """An argparse type: an integer 0 .. :data:`MAX_COUNT`.

    >>> count_option("5")
    5
    >>> count_option("-1")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: '-1' is not a count: expected an integer from 0 to 2**62
    """
    t = text.strip()
    if not (t.isascii() and t.isdigit()) or len(t) > 19 or int(t) > MAX_COUNT:
        raise argparse.ArgumentTypeError(f"{text!r} is not a count: expected an integer from 0 to 2**62")
    return int(t)


def seconds_option(text: str) -> float:
    """An argparse type: a number of seconds >= 0 (``inf`` for no limit), never NaN."""
    try:
        v = float(text)
    except ValueError:
        v = float("nan")
    if not v >= 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds: expected a number >= 0")
    return v

