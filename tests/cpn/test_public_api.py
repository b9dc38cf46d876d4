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
