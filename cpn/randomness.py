"""The random source of the running simulation, for inscriptions that draw random numbers.

A :class:`cpn.Simulator` makes its seeded :class:`random.Random` current for each step
(:func:`random_source`); an inscription reads it with :func:`current_random`, so a seed
reproduces a run.  Apart from the simulator so that whatever unfolds or translates a net
(:mod:`cpn.sim_kernel`, :mod:`cpn.cpntools`) can use it without importing the simulator.
"""

from __future__ import annotations

import contextlib
import contextvars
import random
from collections.abc import Iterator

__all__ = ["current_random", "random_source"]

_RANDOM: contextvars.ContextVar = contextvars.ContextVar("cpn_random_source", default=None)


def current_random() -> random.Random | None:
    """The random source of the simulation whose step is being computed, or
    ``None`` (e.g. while a state space is explored).

    For inscriptions that draw random numbers (CPN ML's ``discrete``,
    ``exponential``, ``CS.ran()`` in models read by :mod:`cpn.cpntools`):
    they draw from the running simulator's seeded source, so a seed
    reproduces the run.

    >>> current_random() is None
    True
    >>> with random_source(random.Random(1)) as r:
    ...     current_random() is r
    True
    """
    return _RANDOM.get()


@contextlib.contextmanager
def random_source(rng: random.Random) -> Iterator[random.Random]:
    """Make *rng* the :func:`current_random` source inside the ``with`` block."""
    token = _RANDOM.set(rng)
    try:
        yield rng
    finally:
        _RANDOM.reset(token)
