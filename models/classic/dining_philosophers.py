"""Dining philosophers, the CPN Tools sample net.

Source: ``cpntools-samples/DiningPhilosophers/DiningPhilosophers.cpn`` (one
page, ``Page``).  CPN ML declarations::

    val n = 5;
    colset PH = index ph with 1..n;
    colset CS = index cs with 1..n;
    var p : PH;
    fun Chopsticks(ph(i)) = 1`cs(i) ++ 1`cs(if i=n then 1 else i+1);

Places ``Think`` (``PH.all()``), ``Eat`` and ``Unused Chopsticks``
(``CS.all()``); transitions ``Take Chopsticks`` (``Think p`` and
``Unused Chopsticks Chopsticks(p)`` to ``Eat p``) and ``Put Down Chopsticks``
(the reverse).  A philosopher takes both chopsticks in one step.

Deviations: none.  ``n`` is a parameter (CPN Tools: ``val n = 5``).  The state
space for ``n = 5`` has 11 nodes and 30 arcs (CPN Tools: 11 / 30).

>>> net = net()
>>> [p.name for p in net.places]
["Page'Eat 1", "Page'Think 1", "Page'Unused Chopsticks 1"]
>>> be = net.binding_element("Take Chopsticks", p=net.places[1].colour_set(1))
>>> print(net.format_state(net.fire(net.initial_state, be)))
Page'Eat 1: 1`ph(1)
Page'Think 1: 1`ph(2)++1`ph(3)++1`ph(4)++1`ph(5)
Page'Unused Chopsticks 1: 1`cs(3)++1`cs(4)++1`cs(5)
"""

from __future__ import annotations

import cpn
from cpn import colours, var

__all__ = ["net"]


def net(n: int = 5) -> cpn.Net:
    """The dining philosophers of CPN Tools with ``n`` philosophers (``n >= 2``)."""
    if n < 2:
        raise ValueError(f"net(n): at least 2 philosophers, got {n}")
    PH = colours.index("PH", 1, n, label="ph")
    CS = colours.index("CS", 1, n, label="cs")
    p = var("p", PH)

    def Chopsticks(p):
        """fun Chopsticks(ph(i)) = 1`cs(i) ++ 1`cs(if i=n then 1 else i+1)"""
        i = int(p)
        return cpn.ms(CS(i), CS(1 if i == n else i + 1))

    page = cpn.Module("Page")
    eat = page.place("Eat", PH)
    think = page.place("Think", PH, init=PH.all())
    unused = page.place("Unused Chopsticks", CS, init=CS.all())

    take = page.transition("Take Chopsticks")
    page.arc(think, take, p)
    page.arc(unused, take, Chopsticks)
    page.arc(take, eat, p)

    put = page.transition("Put Down Chopsticks")
    page.arc(eat, put, p)
    page.arc(put, think, p)
    page.arc(put, unused, Chopsticks)
    return cpn.Net(page, name="DiningPhilosophers")
