"""Fuzzing the CTL parser and checker: token soup from the grammar and raw text.

Whatever the text, :func:`analysis.logic.ctl.check` ends quickly with a result or a
:class:`analysis.logic.errors.CTLError` (a :class:`cpn.CPNError`).
"""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

import cpn
from analysis import ctl, state_space
from models.classic import philosophers

from ._support import LONG, QUICK, ends_well

TOKENS = ["true", "false", "dead", "initial", "not", "!", "~", "and", "or", "&", "|", "&&", "||", "->", "=>",
          "AG", "AF", "EG", "EF", "AX", "EX", "A", "E", "[", "]", "U", "(", ")", ",", "=", "==", "!=", "<", "<=",
          ">", ">=", "+", "-", "0", "1", "2", "99999999999999999999", "-5", "1.5", "1_0", "\u0663",
          'marked("Philosophers\'eat_0 1")', 'tokens("Philosophers\'eat_0 1")', 'enabled("Philosophers\'take_0")',
          'occurs("Philosophers\'take_0")', 'count("Philosophers\'eat_0 1", ())', 'marked("nosuch")',
          'occurs("x", p=1)', '"', "'", "mypred", "tokens(", "count(", "(" * 50, ")" * 50, "not " * 200,
          " and ".join(["true"] * 150), "EX[", "[[[[", "{", "}", "\\", "\x00"]


@pytest.fixture(scope="module")
def ss():
    return state_space(philosophers.pt(2))


formulas = st.lists(st.sampled_from(TOKENS), min_size=0, max_size=25).map(" ".join) | st.text(max_size=60)


def _check(ss, text: str) -> None:
    with ends_well((cpn.CPNError,), 20, text):
        result = ctl.check(ss, text)
        assert result.holds in (True, False)


@QUICK
@given(text=formulas)
def test_fuzz_ctl(fuzz_count, ss, text):
    fuzz_count()
    _check(ss, text)


@pytest.mark.slow
@LONG
@given(text=formulas)
def test_fuzz_ctl_long(fuzz_count, ss, text):
    fuzz_count()
    _check(ss, text)
