"""What a partition worker is given: an importable model name and literal parameters.

Never a pickled net or lambdas: every worker rebuilds the same net from this text
(:meth:`ModelSpec.build`)."""

from __future__ import annotations

import ast
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import cpn
from cpn.errors import CPNError

from ...loading import ModelLoadError, load_model

__all__ = ['ModelSpec', 'ModelSpecError', 'PartitionError', 'as_spec']


class ModelSpecError(ModelLoadError):
    """A :class:`ModelSpec` that cannot be sent to workers or does not build a net."""


class PartitionError(CPNError, RuntimeError):
    """A partition worker failed (its traceback is in the message)."""


def _literal_problem(v: Any, where: str) -> str | None:
    """Why *v* is not a plain Python literal, or ``None`` if it is one."""
    if v is None or isinstance(v, (bool, int, float, complex, str, bytes)):
        if type(v) not in (type(None), bool, int, float, complex, str, bytes):
            return f"{where} = {v!r} is a {type(v).__name__}, a subclass of a literal type"
        return None
    if isinstance(v, (tuple, list, set, frozenset)):
        if type(v) not in (tuple, list, set, frozenset):
            return f"{where} = {v!r} is a {type(v).__name__}, not a plain {type(v).__mro__[1].__name__}"
        for i, x in enumerate(v):
            p = _literal_problem(x, f"{where}[{i}]")
            if p:
                return p
        return None
    if isinstance(v, dict) and type(v) is dict:
        for k, x in v.items():
            p = _literal_problem(k, f"{where} key {k!r}") or _literal_problem(x, f"{where}[{k!r}]")
            if p:
                return p
        return None
    return f"{where} = {v!r} is a {type(v).__name__}"


@dataclass(frozen=True, eq=True)
class ModelSpec:
    """An importable description of a model, from which every worker rebuilds the net.

    Parameters
    ----------
    target : str
        What :func:`analysis.loading.load_model` accepts: ``"package.module:attribute"``
        (a function returning a :class:`cpn.Net` or :class:`cpn.Module`, or a
        net/module object), a ``path.py:attribute`` or a ``.pnml`` path.  On a
        cluster the module must be importable (or the path present) on every node.
    params : mapping
        Keyword arguments for the function: plain Python literals only
        (numbers, strings, tuples, lists, dicts ...), so the description is the
        same text everywhere.

    >>> spec = ModelSpec("models.classic.philosophers:coloured", {"n": 4})
    >>> str(spec)
    'models.classic.philosophers:coloured(n=4)'
    >>> spec.build().name
    'philosophers_coloured_4'
    >>> ModelSpec("models.classic.philosophers:coloured", {"n": lambda: 4})
    Traceback (most recent call last):
    ...
    analysis.explore.partitioned.spec.ModelSpecError: ModelSpec params['n'] = <lambda> is a function; params must be plain Python literals (numbers, strings, tuples, lists, dicts) so that every worker rebuilds the same model from text
    """

    target: str
    params: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        t = self.target
        if not isinstance(t, str):
            what = type(t).__name__
            raise ModelSpecError(
                f"ModelSpec target must be a str naming the model, like "
                f"'models.classic.philosophers:coloured', got {what} {_short(t)}; a net or a "
                f"function is never pickled to workers -- name the importable function that builds it"
            )
        if not t.strip():
            raise ModelSpecError("ModelSpec target is empty; expected 'package.module:attribute'")
        if not isinstance(self.params, Mapping):
            raise ModelSpecError(
                f"ModelSpec params must be a mapping name -> literal, got {type(self.params).__name__} "
                f"{_short(self.params)}"
            )
        params = dict(self.params)
        for k, v in params.items():
            if not isinstance(k, str) or not k.isidentifier():
                raise ModelSpecError(f"ModelSpec params key {k!r} is not a parameter name")
            if callable(v):
                raise ModelSpecError(
                    f"ModelSpec params[{k!r}] = {getattr(v, '__name__', _short(v))} is a function; params "
                    f"must be plain Python literals (numbers, strings, tuples, lists, dicts) so that every "
                    f"worker rebuilds the same model from text"
                )
            problem = _literal_problem(v, f"params[{k!r}]")
            if problem:
                raise ModelSpecError(
                    f"ModelSpec {problem}; params must be plain Python literals (numbers, strings, "
                    f"tuples, lists, dicts) so that every worker rebuilds the same model from text"
                )
        object.__setattr__(self, "params", params)

    def __hash__(self) -> int:
        return hash((self.target, repr(sorted(self.params.items()))))

    def __str__(self) -> str:
        if not self.params:
            return self.target
        args = ", ".join(f"{k}={v!r}" for k, v in self.params.items())
        return f"{self.target}({args})"

    @classmethod
    def parse(cls, text: str) -> ModelSpec:
        """``"pkg.mod:attr(n=3, limit=2)"`` (the :func:`str` form) -> a ModelSpec.

        >>> ModelSpec.parse("models.classic.limit_protocol:net(limit=2, packets=1)").params
        {'limit': 2, 'packets': 1}
        """
        text = text.strip()
        if not text.endswith(")") or "(" not in text:
            return cls(text)
        target, _, rest = text.partition("(")
        try:
            call = ast.parse(f"f({rest}", mode="eval").body
            assert isinstance(call, ast.Call) and not call.args
            params = {kw.arg: ast.literal_eval(kw.value) for kw in call.keywords}
        except (SyntaxError, ValueError, AssertionError):
            raise ModelSpecError(
                f"cannot read {text!r} as 'package.module:attribute(name=literal, ...)'"
            ) from None
        return cls(target.strip(), params)

    def build(self) -> cpn.Net:
        """Import and build the net (what each worker does)."""
        try:
            return load_model(self.target, dict(self.params))
        except ModelSpecError:
            raise
        except ModelLoadError as e:
            raise ModelSpecError(f"ModelSpec {self}: {e}") from None
        except CPNError:
            raise
        except Exception as e:  # an error raised by the model's own code
            raise ModelSpecError(f"ModelSpec {self}: building the model raised {type(e).__name__}: {e}") from e


def _short(v: Any) -> str:
    r = repr(v)
    return r if len(r) <= 60 else r[:57] + "..."


def as_spec(model: ModelSpec | str, params: Mapping[str, Any] | None = None) -> ModelSpec:
    """A :class:`ModelSpec` from a spec or a target string (with *params*)."""
    if isinstance(model, ModelSpec):
        if params:
            raise ModelSpecError(f"params given twice: in {model} and as {params!r}")
        return model
    if isinstance(model, (cpn.Net, cpn.Module)):
        raise ModelSpecError(
            f"a partitioned exploration needs a ModelSpec, not the {type(model).__name__} {model.name!r}: "
            f"workers rebuild the net from an importable name, e.g. "
            f"ModelSpec('models.classic.philosophers:coloured', {{'n': 10}})"
        )
    if isinstance(model, str):
        return ModelSpec(model, params or {})
    raise ModelSpecError(
        f"expected a ModelSpec or a 'package.module:attribute' string, got {type(model).__name__} {_short(model)}"
    )

