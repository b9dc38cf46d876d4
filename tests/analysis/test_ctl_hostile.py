"""Issue 13: CTL formulas nested deeper than the checker can recurse are refused
by the parser with a :class:`CTLSyntaxError` -- never a ``RecursionError``."""

from __future__ import annotations

import pytest

from analysis import ctl, state_space
from analysis.logic.formulas import CTLSyntaxError, parse
from analysis.logic.parser import MAX_DEPTH
from models.classic import philosophers


@pytest.fixture(scope="module")
def ss():
    return state_space(philosophers.pt(3))


DEEP = {
    "not": lambda n: "not " * n + "true",
    "parens": lambda n: "(" * n + "true" + ")" * n,
    "AG": lambda n: "AG " * n + "true",
    "EX": lambda n: "EX " * n + "true",
    "AGnot": lambda n: "AG not " * n + "true",
    "and": lambda n: " and ".join(["true"] * n),
    "or": lambda n: " or ".join(["dead"] * n),
    "implies": lambda n: " -> ".join(["true"] * n),
    "EU": lambda n: "E[ " * n + "true" + " U true ]" * n,
    "arith": lambda n: "tokens(\"Philosophers'eat_0 1\") " + "+ 1 " * n + "< 5",
    "arc": lambda n: "EX[" + "not " * n + "true] true",
    "arc-and": lambda n: "EX[" + " and ".join(["true"] * n) + "] true",
}


@pytest.mark.parametrize("n", [5_000, 300])
@pytest.mark.parametrize("kind", sorted(DEEP))
def test_deep_formulas_are_syntax_errors(ss, kind, n):
    with pytest.raises(CTLSyntaxError, match="nested deeper than"):
        ctl.check(ss, DEEP[kind](n))


@pytest.mark.parametrize("kind", sorted(DEEP))
def test_formulas_within_the_limit_are_checked(ss, kind):
    text = DEEP[kind](MAX_DEPTH // 4)
    result = ctl.check(ss, text)
    assert result.holds in (True, False)
    assert parse(text) is not None
