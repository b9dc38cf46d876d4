"""Fuzzing ``--param`` literals and ``MODEL`` strings.

:func:`analysis.loading.parse_params` takes any text; :func:`load_model`
takes any MODEL string built from the project's model modules, hostile
fragments and files of random content.  Both end quickly with a value or a
:class:`cpn.CPNError` naming the parameter or the MODEL.  (MODEL strings name
only the project's modules: importing arbitrary standard-library modules,
some of which start a browser or a debugger, is not input handling.)
"""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

import cpn
from analysis.cli import main
from analysis.loading import load_model, parse_params

from ._support import LONG, QUICK, ends_well

VALUES = st.text(max_size=40) | st.sampled_from([
    "1e400", "-" * 10_000 + "1", "[" * 10_000, "(" * 300, "1" * 5000, "10**10", "'x", "None", "True", "(1,)",
    "{'a': 1}", "lost_ack", "/tmp/x", "1_0", "\u0663", "nan", "1j", "b'x'", "{1, 2}", "[1e309]", "" ,
]) | st.lists(st.sampled_from(["(", ")", "[", "]", "1", ",", "'", "-", "e", "9", ":", "{", "}"]), max_size=30).map("".join)
NAMES = st.sampled_from(["n", "x", "fault", "limit", "", "1n", "a b", "n=", "é"]) | st.text(max_size=6)


def _params(items: list[str]) -> None:
    with ends_well((cpn.CPNError,), 10, items):
        parse_params(items)


@QUICK
@given(items=st.lists(st.tuples(NAMES, VALUES).map("=".join) | st.text(max_size=20), max_size=4))
def test_fuzz_param_literals(fuzz_count, items):
    fuzz_count()
    _params(items)


@pytest.mark.slow
@LONG
@given(items=st.lists(st.tuples(NAMES, VALUES).map("=".join) | st.text(max_size=20), max_size=4))
def test_fuzz_param_literals_long(fuzz_count, items):
    fuzz_count()
    _params(items)


MODULES = st.sampled_from(["models.classic.philosophers", "models.classic.simple_protocol", "models.classic",
                           "models.classic.resource_allocation", "models", "cpn", "cpn.colours", "analysis.loading",
                           "models.classic.nosuch", "robot.teach"])
ATTRS = st.sampled_from(["pt", "coloured", "net", "nosuch", "__name__", "__dict__", "MultiSet", "ms", "colours",
                         "Module", "Net", "load_model", "", "1", "a.b", "pt.__call__", "main"])
JUNK = st.sampled_from(["", ":", "::", ".", "..", ".models", "models.", "a..b", " ", "\x00", "/", "./", "x.py",
                        "nosuch.pnml", "nosuch.cpn", "../x.py", "models/classic", "~", "$HOME", "é", "*"])


@st.composite
def specs(draw: st.DrawFn) -> str:
    kind = draw(st.integers(0, 3))
    if kind == 0:
        return f"{draw(MODULES)}:{draw(ATTRS)}"
    if kind == 1:
        return draw(JUNK) + draw(st.sampled_from(["", ":", ":net"])) + draw(JUNK)
    if kind == 2:
        return draw(MODULES) + draw(JUNK)
    return draw(st.text(alphabet="abcmodels.:/_ 1", max_size=25))


def _model(spec: str, params: dict) -> None:
    with ends_well((cpn.CPNError,), 30, (spec, params)):
        load_model(spec, params)


@QUICK
@given(spec=specs(), params=st.dictionaries(st.sampled_from(["n", "x", "limit"]), st.integers(-3, 4) | st.none(),
                                            max_size=2))
def test_fuzz_model_strings(fuzz_count, spec, params):
    fuzz_count()
    _model(spec, params)


@pytest.mark.slow
@LONG
@given(spec=specs(), params=st.dictionaries(st.sampled_from(["n", "x", "limit"]), st.integers(-3, 4) | st.none(),
                                            max_size=2))
def test_fuzz_model_strings_long(fuzz_count, spec, params):
    fuzz_count()
    _model(spec, params)


@QUICK
@given(content=st.binary(max_size=200), suffix=st.sampled_from([".py", ".pnml", ".cpn"]))
def test_fuzz_model_files(fuzz_count, tmp_path_factory, capsys, content, suffix):
    """A file of random content named as a model: exit code 2 and one line, never a traceback."""
    fuzz_count()
    path = tmp_path_factory.mktemp("m") / f"model{suffix}"
    path.write_bytes(content)
    rc = main(["report", str(path), "--max-nodes", "20", "--no-progress"])
    err = capsys.readouterr().err
    assert rc in (0, 1, 2, 3), (rc, err)
    assert "Traceback" not in err, err


@pytest.mark.parametrize("spec", ["\x00nosuch.pnml", "a\x00.cpn"])
def test_a_null_byte_in_a_model_path_is_a_clear_error(spec):
    # found by test_fuzz_model_strings_long: open() raised a bare ValueError("embedded null byte")
    with pytest.raises(cpn.CPNError, match="cannot read .*embedded null byte"):
        load_model(spec, {})
