"""Resource allocation, the CPN Tools sample net (state-space version).

Source: ``cpntools-samples/ResourceAllocation/ResourceAllocation_OG.cpn``
(page ``Top``; its empty ``StateSpaceQueries`` page is left out).  CPN ML
declarations::

    colset U = with p | q;
    colset E = with e;
    var x : U;

Two kinds of processes (``p`` and ``q``) cycle through states ``A``..``E``
using resources ``R``, ``S`` and ``T``.  Initial marking: ``A = 3`q``,
``B = 2`p``, ``R = 1`e``, ``S = 3`e``, ``T = 2`e``.

=====  =====================================================================
T1     ``A x``, ``R e``, ``S e`` -> ``B x``; guard ``[x=q]``
T2     ``B x``, ``S (case x of p => 2`e | q => 1`e)`` -> ``C x``
T3     ``C x``, ``T (if x=p then 1`e else empty)`` -> ``D x``,
       ``R (if x=q then 1`e else empty)``
T4     ``D x``, ``T e`` -> ``E x``
T5     ``E x`` -> ``S 2`e``, ``T (case x of p => 2`e | q => 1`e)``,
       ``B (if x=p then 1`p else empty)``, ``A (if x=q then 1`q else empty)``
=====  =====================================================================

Deviations: none.  Values of the enumerations are the strings ``"p"``,
``"q"`` and ``"e"``.  State space: 13 nodes, 20 arcs (CPN Tools: 13 / 20).

>>> net = net()
>>> [t.name for t in net.transitions]
["Top'T3 1", "Top'T4 1", "Top'T5 1", "Top'T2 1", "Top'T1 1"]
>>> for be in net.enabled(net.initial_state): print(net.format_binding(be))
(Top'T2 1, <x=p>)
(Top'T1 1, <x=q>)
"""

from __future__ import annotations

import cpn
from cpn import colours, empty, ms, var

__all__ = ["net"]


def net() -> cpn.Net:
    """The resource allocation net of CPN Tools, as shipped."""
    U = colours.enum("U", "p", "q")
    E = colours.enum("E", "e")
    x = var("x", U)
    e = cpn.Const("e")

    top = cpn.Module("Top")
    D = top.place("D", U)
    C = top.place("C", U)
    A = top.place("A", U, init=ms("q", "q", "q"))
    B = top.place("B", U, init=ms("p", "p"))
    R = top.place("R", E, init=ms("e"))
    S = top.place("S", E, init=ms("e", "e", "e"))
    T = top.place("T", E, init=ms("e", "e"))
    Ep = top.place("E", U)

    def case_x(x):
        """case x of p => 2`e | q => 1`e"""
        return ms("e", "e") if x == "p" else ms("e")

    t3 = top.transition("T3")
    top.arc(C, t3, x)
    top.arc(T, t3, lambda x: ms("e") if x == "p" else empty)
    top.arc(t3, D, x)
    top.arc(t3, R, lambda x: ms("e") if x == "q" else empty)

    t4 = top.transition("T4")
    top.arc(D, t4, x)
    top.arc(T, t4, e)
    top.arc(t4, Ep, x)

    t5 = top.transition("T5")
    top.arc(Ep, t5, x)
    top.arc(t5, S, 2 * e)
    top.arc(t5, T, case_x)
    top.arc(t5, B, lambda x: ms("p") if x == "p" else empty)
    top.arc(t5, A, lambda x: ms("q") if x == "q" else empty)

    t2 = top.transition("T2")
    top.arc(B, t2, x)
    top.arc(S, t2, case_x)
    top.arc(t2, C, x)

    t1 = top.transition("T1", guard=lambda x: x == "q")
    top.arc(A, t1, x)
    top.arc(R, t1, e)
    top.arc(S, t1, e)
    top.arc(t1, B, x)
    return cpn.Net(top, name="ResourceAllocation")
