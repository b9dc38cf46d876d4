"""Issue 13: the standard report on extreme state spaces.

An empty space (``max_nodes=0``) claims no bound; token counts beyond 64 bits
are reported exactly; very large bounds stay apart in the text report.
"""

from __future__ import annotations

import json

import pytest

import cpn
from analysis import standard_report, state_space
from analysis.report.render_json import render_json
from analysis.report.render_text import render_text


def _net(a_tokens: int, b_tokens: int = 0) -> cpn.Net:
    top = cpn.Module("M")
    a = top.place("A", cpn.UNIT, init=cpn.MultiSet({(): a_tokens}))
    b = top.place("B", cpn.UNIT, init=cpn.MultiSet({(): b_tokens}))
    t = top.transition("T")
    top.arc(a, t, None)
    top.arc(t, b, None)
    return cpn.Net(top)


@pytest.mark.parametrize("backend", ["auto", "python"])
def test_no_node_explored_claims_no_bound(backend):
    ss = state_space(_net(5), max_nodes=0, backend=backend)
    assert ss.num_nodes == 0 and ss.status == "Partial"
    r = standard_report(ss)
    assert "M'A 1" not in r.boundedness.integer  # not "bounded by 0": nothing is known
    assert r.boundedness.max_tokens_per_marking is None
    text = render_text(r, generated="now")
    assert "no node was explored" in text
    assert json.loads(render_json(r))["boundedness"]["places"] == {}


@pytest.mark.parametrize("count", [2**63, 2**64 + 5, 10**30])
def test_token_counts_beyond_64_bits(count):
    ss = state_space(_net(count, 10**25), max_nodes=3, backend="python")
    r = standard_report(ss)
    assert r.boundedness.integer["M'A 1"] == (count, count - 2)
    assert r.boundedness.integer["M'B 1"] == (10**25 + 2, 10**25)
    assert r.boundedness.max_tokens_per_marking == count + 10**25
    assert r.boundedness.max_tokens_in_place == max(count, 10**25 + 2)


def test_large_bounds_stay_apart_in_the_text_report():
    ss = state_space(_net(10**30), max_nodes=3, backend="python")
    text = render_text(standard_report(ss), generated="now")
    line = next(ln for ln in text.splitlines() if ln.strip().startswith("M'A 1"))
    assert line.split()[2:] == [str(10**30), str(10**30 - 2)]  # after the name M'A 1


def test_auto_backend_with_counts_beyond_64_bits():
    ss = state_space(_net(2**64 + 5), max_nodes=3)
    assert standard_report(ss).boundedness.integer["M'A 1"][0] == 2**64 + 5


def test_limits_beyond_int64_are_no_limit():
    from analysis.explore.compiled import why_not

    net = _net(5)
    assert why_not(net) is None  # the compiled backend takes this net
    ss = state_space(net, max_nodes=10**30, max_arcs=10**30)
    assert ss.status == "Full" and ss.num_nodes == 6
