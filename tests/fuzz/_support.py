"""Settings and checks shared by the fuzz targets."""

from __future__ import annotations

import time
from contextlib import contextmanager
from typing import Any, Iterator

from hypothesis import HealthCheck, settings

#: the default suite's profile, and the long one (``-m slow``)
QUICK = settings(max_examples=40, deadline=None, derandomize=True, database=None,
                 suppress_health_check=list(HealthCheck))
LONG = settings(QUICK, max_examples=1500, derandomize=False)

#: errors that are never an answer to bad input
FORBIDDEN = (RecursionError, OverflowError, MemoryError, KeyError, IndexError, AttributeError, NameError,
             SyntaxError, ZeroDivisionError, UnboundLocalError, AssertionError, FloatingPointError)


@contextmanager
def ends_well(allowed: tuple[type, ...], seconds: float, what: Any) -> Iterator[None]:
    """The block ends within *seconds* with a result or with one of the project's *allowed*
    errors, whose message is not empty; any other exception fails the test."""
    t0 = time.perf_counter()
    try:
        yield
    except allowed as e:
        if isinstance(e, FORBIDDEN) and not _project_error(e):
            raise AssertionError(f"{type(e).__name__} for input {_show(what)}: {e}") from e
        assert str(e).strip(), f"{type(e).__name__} with an empty message for input {_show(what)}"
    finally:
        elapsed = time.perf_counter() - t0
    assert elapsed < seconds, f"took {elapsed:.1f} s (bound {seconds} s) for input {_show(what)}"


def _project_error(e: BaseException) -> bool:
    mod = type(e).__module__
    return mod.startswith(("cpn", "robot", "analysis"))


def _show(what: Any) -> str:
    r = repr(what)
    return r if len(r) < 400 else r[:300] + f"... ({len(r)} characters)"
