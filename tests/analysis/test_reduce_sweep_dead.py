"""The sweep-line keeps its dead markings compactly (analysis.reduce.sweep.DeadMarkings).

Canonical bytes in one buffer, spilled to a temporary file past
``SPILL_BYTES``; each dead marking once even when a later sweep (after
regress arcs) expands its state again; decoded markings equal to the full
state space's.
"""

from __future__ import annotations

import pickle

import pytest

import cpn
from analysis import boundedness, standard_report, state_space
from analysis.reduce import Sweep
from analysis.reduce import sweep as sweep_mod
from cpn import colours, var
from models.classic import timed_protocol


def _dead(ss) -> list:
    return [ss.state(n) for n in ss.dead_markings()]


def _cycle_with_exits(top_value: int = 3) -> cpn.Net:
    """X counts 0..top_value and back to 0 (a regress arc for the measure X); at every count
    Exit ends the run with the count on Y: top_value + 1 dead markings, each reached again by
    every sweep that starts from the persistent X = 0."""
    INT = colours.integer("INT")
    x = var("x", INT)
    top = cpn.Module("CycleExits")
    X = top.place("X", INT, init=[0])
    Y = top.place("Y", INT)
    up = top.transition("Up", guard=lambda x: x < top_value)
    top.arc(X, up, x)
    top.arc(up, X, lambda x: x + 1)
    back = top.transition("Back", guard=lambda x: x == top_value)
    top.arc(X, back, x)
    top.arc(back, X, 0)
    ex = top.transition("Exit")
    top.arc(X, ex, x)
    top.arc(ex, Y, x)
    return cpn.Net(top)


def _measure(s):
    xs = list(s.marking[0])
    return xs[0] if xs else 100


@pytest.mark.parametrize("spill", [None, 16])
def test_dead_markings_are_kept_once_across_sweeps(monkeypatch, spill):
    if spill is not None:
        monkeypatch.setattr(sweep_mod, "SPILL_BYTES", spill)
    net = _cycle_with_exits()
    full = state_space(net)
    sw = state_space(net, reduce=Sweep(measure=_measure))
    assert sw.regress_arcs > 0 and sw.sweeps > 1
    dead = sw.dead_states()
    assert len(dead) == len(set(dead)) == len(full.dead_markings()) == 4
    assert set(dead) == set(_dead(full))
    assert (sw._dead.spilled > 0) == (spill is not None)


@pytest.mark.parametrize("spill", [64, 1 << 30])
def test_spilled_dead_markings_decode_to_the_full_state_spaces(monkeypatch, spill):
    monkeypatch.setattr(sweep_mod, "SPILL_BYTES", spill)
    tp = timed_protocol.net(packets=("a", "b"), net_delay=(25, 26), success=10)
    full = state_space(tp)
    sw = state_space(tp, reduce="sweep")
    dead = sw.dead_states()
    assert len(dead) == len(set(dead)) == len(full.dead_markings())
    assert set(dead) == set(_dead(full)) and boundedness(sw) == boundedness(full)
    assert [sw.state(n) for n in sw.dead_markings()] == dead
    assert (sw._dead.spilled > 0) == (spill == 64)
    assert "dead markings kept" in sw.reduction.info or "dead markings kept" in sw.info
    text = standard_report(sw).text()
    assert "Dead marking 1:" in text
    again = pickle.loads(pickle.dumps(sw._dead))
    assert list(again) == dead


def test_memory_per_dead_marking_is_small():
    """Per dead marking: its bytes and an 8-byte offset, far below a decoded cpn.State."""
    INT = colours.integer("INT", timed=True)
    PAIR = colours.product("PAIR", colours.integer("I"), colours.integer("V"))
    n = var("n", INT)
    top = cpn.Module("Ticks")
    clock = top.place("Clock", INT, init=[0])
    tick = top.transition("Tick", delay=1, guard=lambda n: n < 300)
    top.arc(clock, tick, n)
    top.arc(tick, clock, lambda n: n + 1)
    stop = top.transition("Stop")
    top.arc(clock, stop, n)
    for i in range(4):
        top.arc(stop, top.place(f"Log{i}", PAIR), lambda n, i=i: cpn.ms((n, i)))
    sw = state_space(cpn.Net(top), reduce="sweep")
    assert len(sw.dead_markings()) == 301 and sw.widest_layer <= 3
    assert sw._dead.nbytes() < 301 * 64
    assert any(sw._dead._inline)   # the log places' multisets never repeat: written into the records
    full = state_space(cpn.Net(top))
    assert set(sw.dead_states()) == set(_dead(full))
