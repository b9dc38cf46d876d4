"""Fuzzing the software PMAC's command language and expression parser.

Random command lines built from the card's words and hostile numbers are
sent to a :class:`robot.pmac.commands.CommandPort`; after each the card runs
a few servo cycles.  Every line ends quickly with replies or a
:class:`robot.errors.RobotError` (ERR003 and friends), no variable ever holds
infinity or NaN, and the card keeps running.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from robot.errors import RobotError
from robot.pmac.card import Card
from robot.pmac.commands import CommandPort
from robot.pmac.expr import evaluate, parse_expression

from ._support import LONG, QUICK, ends_well

NUMBERS = st.sampled_from(["0", "1", "2", "8", "10", "-1", "1.5", ".5", "100", "8191", "8192", "9" * 30, "9" * 400,
                           "9" * 5000, "$FF", "$" + "F" * 300, "1E3", "0.0000001", "-0", "3713707", "1"])
WORDS = st.sampled_from([
    "#1", "#2", "#9", "&1", "&2", "#", "&", "J+", "J-", "J/", "J=", "J:", "J^", "HM", "HMZ", "K", "$", "P", "V",
    "F", "?", "??", "B1", "R", "S", "Q", "A", "H", "%", "PR", "DEFINE ROT ", "DELETE ROT", "OPEN PROG ",
    "OPEN ROT", "CLEAR", "CLOSE", "LIST PROG ", "SIZE", "UNDEFINE", "UNDEFINE ALL", "$$$", "\x01", "\x0b", "\x18",
    "#1->", "1000X", "X", "Y", "Z", "I", "P", "Q", "M", "=", "..", "+", "-", "*", "/", "(", ")", "SIN(", "SQRT(",
    "LN(", "EXP(", "ATAN(", "INC", "ABS", "LINEAR", "RAPID", "TA", "TS", "F", "DWELL", "CIRCLE1", "I10=",
    "I122=", "I130=", "I5187=", "M1->", ";", " ",
])
LINES = st.lists(WORDS | NUMBERS, min_size=1, max_size=12).map("".join) | st.text(max_size=40)


def _run(lines: list[str]) -> None:
    card = Card(motors=2, coord_systems=2, trace=False)
    port = CommandPort(card)
    for line in lines:
        with ends_well((RobotError,), 20, line):
            port.execute(line)
        with ends_well((RobotError,), 20, ("advance after", line)):
            card.advance(0.002)
        for table in card.vars._store.values():
            assert all(math.isfinite(v) for v in table.values()), line
        for mt in card.motors.values():
            assert math.isfinite(mt.commanded) or not mt.closed_loop, line


@QUICK
@given(lines=st.lists(LINES, min_size=1, max_size=6))
def test_fuzz_pmac_commands(fuzz_count, lines):
    fuzz_count()
    _run(lines)


@pytest.mark.slow
@LONG
@given(lines=st.lists(LINES, min_size=1, max_size=10))
def test_fuzz_pmac_commands_long(fuzz_count, lines):
    fuzz_count()
    _run(lines)


EXPRS = st.recursive(
    NUMBERS | st.sampled_from(["P1", "I10", "Q" + "9" * 20, "M8191"]),
    lambda e: st.tuples(e, st.sampled_from("+-*/"), e).map("".join) | e.map(lambda x: f"({x})")
    | e.map(lambda x: "-" + x) | st.tuples(st.sampled_from(["SIN", "SQRT", "LN", "EXP", "ACOS"]), e).map(
        lambda t: f"{t[0]}({t[1]})"),
    max_leaves=40,
) | st.text(alphabet="()+-*/$.0123456789PQIMSQRTLNEX", max_size=200)


def _expression(text: str) -> None:
    with ends_well((RobotError,), 10, text):
        tree, _ = parse_expression(text, 0)
        value = evaluate(tree, lambda kind, n: 1e300 if n == 1 else 2.0)
        assert math.isfinite(value)


@QUICK
@given(text=EXPRS)
def test_fuzz_pmac_expressions(fuzz_count, text):
    fuzz_count()
    _expression(text)


@pytest.mark.slow
@LONG
@given(text=EXPRS)
def test_fuzz_pmac_expressions_long(fuzz_count, text):
    fuzz_count()
    _expression(text)
