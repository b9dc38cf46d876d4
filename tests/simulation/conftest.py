"""Small nets shared by the simulation tests."""

from __future__ import annotations

import pytest

import cpn
from cpn import colours, var


def ticker(limit: int = 4) -> cpn.Net:
    """A deterministic timed net: Tick takes n@t from C and puts n+1 back
    with delay n+1 while n < limit -- it occurs at times 0, 1, 3, 6, 10, ..."""
    N = colours.integer("N", 0, 100, timed=True)
    n = var("n", N)
    top = cpn.Module("Clock")
    c = top.place("C", N, init=[0])
    tick = top.transition("Tick", guard=lambda n: n < limit, delay=lambda n: n + 1)
    top.arc(c, tick, n)
    top.arc(tick, c, lambda n: n + 1)
    return cpn.Net(top)


def ring(n: int = 3) -> cpn.Net:
    """An untimed live net: tokens move around a ring of n positions."""
    PH = colours.index("PH", 1, n)
    p = var("p", PH)
    top = cpn.Module("Ring")
    a = top.place("A", PH, init=PH.all())
    b = top.place("B", PH)
    go = top.transition("Go")
    top.arc(a, go, p)
    top.arc(go, b, p)
    back = top.transition("Back")
    top.arc(b, back, p)
    top.arc(back, a, lambda p: PH.succ(p))
    return cpn.Net(top)


def philosophers(n: int = 3) -> cpn.Net:
    """The shared coloured dining philosophers (``models.classic.philosophers.coloured``)."""
    from models.classic.philosophers import coloured

    return coloured(n)


@pytest.fixture
def ticker_net() -> cpn.Net:
    return ticker()


@pytest.fixture
def ring_net() -> cpn.Net:
    return ring()


class _Nets:
    ticker = staticmethod(ticker)
    ring = staticmethod(ring)
    philosophers = staticmethod(philosophers)


@pytest.fixture
def nets() -> type[_Nets]:
    """The factories above (conftest is not importable under --import-mode=importlib)."""
    return _Nets
