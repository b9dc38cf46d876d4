"""The public surface of :mod:`cpn`: every exported name exists and is documented."""

import inspect

import cpn


def test_all_names_exist_and_have_docstrings():
    for name in cpn.__all__:
        obj = getattr(cpn, name)
        if inspect.isclass(obj) or inspect.isfunction(obj) or inspect.ismodule(obj):
            assert obj.__doc__, f"cpn.{name} has no docstring"


def test_engine_api_doc_names_exist():
    # the names the contributor doc (docs/engine-api.md) relies on
    for name in ["Module", "Net", "var", "ms", "empty", "colours", "P_HIGH", "P_NORMAL", "P_LOW",
                 "MultiSet", "TimedMultiSet", "BindingElement", "State", "Tuple"]:
        assert name in cpn.__all__, name
    for method in ["enabled", "fire", "successors", "enabling_time", "condense", "place_index",
                   "place", "transition", "tokens", "state", "format_state", "format_binding",
                   "marking", "binding_element"]:
        assert callable(getattr(cpn.Net, method)), method


def test_version():
    assert cpn.__version__.count(".") == 2


def test_transition_lookup_accepts_its_own_instances():
    import pytest

    from models.classic import philosophers

    net, other = philosophers.coloured(3), philosophers.coloured(3)
    t = net.transitions[1]
    assert net.transition(t) is t and net.transition(t.name) is t and net.transition(1) is t
    assert "def explore(" in net.source(t) and "def succ(" in net.source(t)
    with pytest.raises(cpn.UnknownElementError, match="another net"):
        other.transition(t)
