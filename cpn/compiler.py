"""Compiling transition instances into fast Python functions.

A net compiles each transition instance once, in two stages:

1. :func:`cpn.binding_plan.binding_plan` decides, when the net is built, how
   the instance's enabled bindings are found (matchers over input places,
   guard conjuncts and demand checks placed where their variables are bound,
   enumerations of free variables) and what an occurrence does; it raises
   every error a model can be rejected for;
2. :func:`cpn.emit.generate` writes that plan as Python source and compiles
   it, the first time a generated function is asked for:

   * ``enum(M)`` yields the bindings (tuples of values in the order of
     :attr:`CompiledTransition.variables`) enabled in marking tuple ``M`` --
     for a timed net it yields ``(binding, ready_time)``;
   * ``apply(M, binding, now)`` returns the marking tuple after the occurrence;
   * ``succ`` and ``explore`` (untimed nets) fuse the two;
   * ``prefix(M)`` (None unless the plan has occurrence-only enumerations,
     :attr:`cpn.binding_plan.BindingPlan.enabling_steps`) yields the enabled
     prefixes the simulator counts bindings by.

A *constant* transition (an untimed net's transition whose arcs all carry
constant tokens, with no guard or code: every transition of a P/T net) skips
both stages when the net is built: :mod:`cpn.constant` runs it from data, and
its plan and source are made only when asked for.

The plan is kept in :attr:`CompiledTransition.plan` (``print`` it) and the
generated source in :attr:`CompiledTransition.source`, for the curious.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Any

from .binding_plan import BindingPlan, binding_plan
from .constant import ConstantMemo, ConstantTransition, constant_transition
from .emit import generate
from .flatten import FlatNet, FlatTransition
from .inscriptions import Var

__all__ = ["CompiledTransition", "compile_transition"]


class CompiledTransition:
    """One transition instance, analysed at once and compiled on first use.

    The binding plan's variables, the reads and writes and every error a
    model can be rejected for are worked out when the net is built; the
    generated functions (``enum``, ``apply``, ``succ``, ``explore``, their
    ``source`` and ``namespace``) are made the first time one is asked for,
    so a large net loads in time linear in its size and a backend that never
    runs them (the compiled one) never pays for them.  A constant transition
    (*constant* given) runs the shared functions of :mod:`cpn.constant` and
    makes its plan only when asked for.
    """

    _LAZY = frozenset(("enum", "apply", "succ", "explore", "prefix", "namespace", "source"))
    _CONSTANT = frozenset(("enum", "apply", "succ", "explore"))

    def __init__(self, index: int, name: str, priority: int, variables: tuple[str, ...],
                 reads: frozenset[int], writes: frozenset[int], inputs: frozenset[int],
                 outputs: frozenset[int], make_plan: Callable[[], BindingPlan], check_colours: bool = True,
                 memo_places: frozenset[int] = frozenset(), constant: ConstantTransition | None = None) -> None:
        self.index = index
        self.name = name
        self.priority = priority
        self.variables = variables
        self.reads = reads
        self.writes = writes
        self.inputs = inputs
        self.outputs = outputs
        self._make_plan = make_plan
        self._check_colours = check_colours
        self._instance: Any = None
        self.memo_places = memo_places  # places explore() takes a memo dict for (X[p])
        self.constant = constant  # its enum, apply, succ and explore are bound on first use (__getattr__)

    def bind_instance(self, ti: Any) -> None:
        """The transition instance the fused generators put in their binding elements."""
        self._instance = ti
        if self.constant is not None:
            self.constant.instance = ti
        ns = self.__dict__.get("namespace")
        if ns is not None:
            ns["_T"] = ti

    def __getattr__(self, name: str) -> Any:
        if name == "plan":
            self.plan = self._make_plan()
            return self.plan
        if name in CompiledTransition._CONSTANT and self.constant is not None:
            fn = getattr(self.constant, name)  # the shared functions of cpn.constant, bound to its data
            setattr(self, name, fn)
            return fn
        if name in CompiledTransition._LAZY:
            ns, source = generate(self.plan, self._check_colours)
            ns["_T"] = self._instance
            self.namespace = ns
            self.source = source
            if self.constant is None:
                self.enum = ns["enum"]
                self.apply = ns["apply"]
                self.succ = ns.get("succ")
                self.explore = ns.get("explore")
            self.prefix = ns.get("prefix")
            return self.__dict__[name]
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def __repr__(self) -> str:
        return f"<compiled transition {self.name}>"


def compile_transition(
    flat: FlatNet,
    ft: FlatTransition,
    globals_: dict[str, Var],
    check_colours: bool = True,
    timed_net: bool | None = None,
    memo: ConstantMemo | None = None,
) -> CompiledTransition:
    """Plan one transition instance; its enum/apply functions are generated on first use.

    *timed_net* (whether any place is timed) is computed when not given; a
    net passes it, so that building a net does not scan its places once per
    transition, and one *memo* of what its constant inscriptions are
    (:class:`cpn.constant.ConstantMemo`).
    """
    if timed_net is None:
        timed_net = any(p.colour_set.timed for p in flat.places)
    tn: bool = timed_net
    # a partial, not a closure: one object per transition instead of a function and its five cells
    make_plan = partial(binding_plan, flat, ft, globals_, check_colours, tn)
    const = constant_transition(ft, flat.places, tn, check_colours, memo)
    if const is not None:
        return CompiledTransition(ft.index, ft.name, ft.decl.priority, (), const.reads, const.writes, const.inputs,
                                  const.outputs, make_plan, check_colours, const.memo_places, const)
    plan = make_plan()
    inputs = frozenset(plan.input_places)
    c = CompiledTransition(
        index=ft.index,
        name=ft.name,
        priority=ft.decl.priority,
        variables=plan.variables,
        reads=inputs | frozenset(i.place for i in plan.inhibitors),
        writes=plan.written,
        inputs=inputs,
        outputs=frozenset(p for p, _ in plan.outputs),
        make_plan=make_plan,
        check_colours=check_colours,
        memo_places=plan.memo_places,
    )
    c.plan = plan
    return c
