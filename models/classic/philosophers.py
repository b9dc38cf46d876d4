"""Dining philosophers, as a P/T net and as a coloured net, for benchmarks and tests.

Not a translation of a CPN Tools file (that one is
:mod:`models.classic.dining_philosophers`): these are the two textbook
formulations with separate *take left* and *take right* steps, which can
deadlock (every philosopher holding the left fork).

:func:`pt` -- the P/T net for ``n`` philosophers ``i = 0..n-1``.  Places
``think_i`` (one token), ``hasLeft_i``, ``eat_i``, ``fork_i`` (one token), all of
colour set ``UNIT``; transitions

* ``takeLeft_i``:  ``think_i + fork_i -> hasLeft_i``
* ``takeRight_i``: ``hasLeft_i + fork_(i+1 mod n) -> eat_i``
* ``release_i``:   ``eat_i -> think_i + fork_i + fork_(i+1 mod n)``

:func:`coloured` -- the same net folded over ``PH = index 1..n``: places
``Think`` and ``Fork`` (``PH.all()``), ``HasLeft`` and ``Eat``; transitions
``TakeLeft`` (``Think p + Fork p -> HasLeft p``), ``TakeRight``
(``HasLeft p + Fork (p mod n)+1 -> Eat p``) and ``Release``
(``Eat p -> Think p + Fork p + Fork (p mod n)+1``).

Both have the same state space, with one dead marking (all philosophers
holding their left fork): 6 nodes / 8 arcs for ``n = 2``, 82 / 265 for
``n = 5``.

>>> net = pt(2)
>>> net.places[0].name, net.transitions[0].name
("Philosophers'think_0 1", "Philosophers'takeLeft_0 1")
>>> len(net.successors(net.initial_state))
2
>>> cnet = coloured(2)
>>> [be for be, _ in cnet.successors(cnet.initial_state)]
[(Philosophers'TakeLeft 1, <p=ph(1)>), (Philosophers'TakeLeft 1, <p=ph(2)>)]
"""

from __future__ import annotations

import cpn
from cpn import colours, var

__all__ = ["coloured", "pt"]


def pt(n: int = 5) -> cpn.Net:
    """The P/T dining philosophers with ``n`` philosophers (``n >= 2``)."""
    if n < 2:
        raise ValueError(f"pt(n): at least 2 philosophers, got {n}")
    U = colours.UNIT
    top = cpn.Module("Philosophers")
    think = [top.place(f"think_{i}", U, init=[()]) for i in range(n)]
    has_left = [top.place(f"hasLeft_{i}", U) for i in range(n)]
    eat = [top.place(f"eat_{i}", U) for i in range(n)]
    fork = [top.place(f"fork_{i}", U, init=[()]) for i in range(n)]
    for i in range(n):
        j = (i + 1) % n
        tl = top.transition(f"takeLeft_{i}")
        top.arc(think[i], tl)
        top.arc(fork[i], tl)
        top.arc(tl, has_left[i])
        tr = top.transition(f"takeRight_{i}")
        top.arc(has_left[i], tr)
        top.arc(fork[j], tr)
        top.arc(tr, eat[i])
        rl = top.transition(f"release_{i}")
        top.arc(eat[i], rl)
        top.arc(rl, think[i])
        top.arc(rl, fork[i])
        top.arc(rl, fork[j])
    return cpn.Net(top, name=f"philosophers_pt_{n}")


def coloured(n: int = 5) -> cpn.Net:
    """The coloured dining philosophers over ``PH = index 1..n`` (``n >= 2``)."""
    if n < 2:
        raise ValueError(f"coloured(n): at least 2 philosophers, got {n}")
    PH = colours.index("PH", 1, n, label="ph")
    p = var("p", PH)

    def right(p, PH=PH):
        """Fork (p mod n)+1: the right-hand fork of philosopher p."""
        return PH.succ(p)

    top = cpn.Module("Philosophers")
    think = top.place("Think", PH, init=PH.all())
    has_left = top.place("HasLeft", PH)
    eat = top.place("Eat", PH)
    fork = top.place("Fork", PH, init=PH.all())
    tl = top.transition("TakeLeft")
    top.arc(think, tl, p)
    top.arc(fork, tl, p)
    top.arc(tl, has_left, p)
    tr = top.transition("TakeRight")
    top.arc(has_left, tr, p)
    top.arc(fork, tr, right)
    top.arc(tr, eat, p)
    rl = top.transition("Release")
    top.arc(eat, rl, p)
    top.arc(rl, think, p)
    top.arc(rl, fork, lambda p, PH=PH: cpn.ms(p, PH.succ(p)))
    return cpn.Net(top, name=f"philosophers_coloured_{n}")
