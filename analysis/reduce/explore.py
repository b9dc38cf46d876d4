"""The ``reduce=`` option of :func:`analysis.state_space`: specs and the reduced run.

A reduction is named by a string (``"stubborn"``, ``"symmetry"``,
``"sweep"``, joined by ``+`` for combinations) or given as a spec with
options (:class:`Stubborn`, :class:`Symmetry`, :class:`Sweep`), or a tuple
of those.  Stubborn sets and symmetry wrap the net's transition system
(stubborn sets inside: a representative's stubborn successors are made
canonical); the sweep-line is an explorer of its own, over the wrapped
system, and gives a :class:`~analysis.reduce.sweep.SweepLineResult`.
"""

from __future__ import annotations

import time as _time
from array import array
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import cpn

from .base import Reduction, ReductionError

__all__ = ["Stubborn", "Symmetry", "Sweep", "specs", "reduced_state_space", "for_cli"]


@dataclass(frozen=True)
class Stubborn:
    """Stubborn sets.

    Parameters
    ----------
    properties : sequence of formulas (texts or :class:`analysis.logic.ctl.Formula`)
        Keep the verdicts of these (LTL without next, see
        :mod:`analysis.reduce.formulas`): the places they read become visible
        and the cycle proviso applies.  Empty (default): keep the dead markings.
    visible : sequence of place names
        More places to keep visible.
    level : ``"auto"``, ``"bindings"`` or ``"transitions"``
        Dependencies between binding elements of the unfolding, or between
        transition instances (see :mod:`analysis.reduce.stubborn`).
    """

    properties: Sequence[Any] = ()
    visible: Sequence[str] = ()
    level: str = "auto"
    name = "stubborn"


@dataclass(frozen=True)
class Symmetry:
    """Symmetry reduction by the colour sets declared symmetric
    (``colours.index(..., symmetric=True)``, the MCC's cyclic-enumeration and
    finite-enumeration sorts of symmetric nets), see :mod:`analysis.reduce.symmetry`.

    Parameters
    ----------
    colour_sets : sequence of str, optional
        Only these of the symmetric colour sets (by name); default all.
    """

    colour_sets: Sequence[str] | None = None
    name = "symmetry"


@dataclass(frozen=True)
class Sweep:
    """The sweep-line.

    Parameters
    ----------
    measure : callable, optional
        ``measure(state) -> value`` (comparable): the progress measure.
        Default: the model time of timed nets.  A measure that decreases along
        an arc (a regress arc) is allowed: the target is kept and swept again.
    """

    measure: Callable[[Any], Any] | None = None
    name = "sweep"


_NAMES = {"stubborn": Stubborn, "symmetry": Symmetry, "sweep": Sweep}


def specs(reduce: Any) -> tuple[Any, ...]:
    """The reduction specs of a ``reduce=`` value, in a fixed order (stubborn, symmetry, sweep)."""
    items: list[Any] = []
    raw = [reduce] if isinstance(reduce, (str, Stubborn, Symmetry, Sweep)) else reduce
    try:
        raw = list(raw)
    except TypeError:
        raise ReductionError(f"reduce must be 'stubborn', 'symmetry', 'sweep', a '+' combination, a spec "
                             f"(Stubborn(...), Symmetry(...), Sweep(...)) or a tuple of them; got {reduce!r}") from None
    for x in raw:
        if isinstance(x, str):
            for part in x.split("+"):
                part = part.strip().lower()
                if part not in _NAMES:
                    raise ReductionError(f"unknown reduction {part!r} in reduce={reduce!r}; the reductions are "
                                         f"'stubborn', 'symmetry' and 'sweep' (combined with '+')")
                items.append(_NAMES[part]())
        elif isinstance(x, (Stubborn, Symmetry, Sweep)):
            items.append(x)
        else:
            raise ReductionError(f"reduce={reduce!r}: {x!r} is not a reduction name or spec")
    seen: dict[str, Any] = {}
    for x in items:
        if x.name in seen and seen[x.name] != x:
            raise ReductionError(f"reduce={reduce!r} names {x.name} twice with different options")
        seen[x.name] = x
    if not seen:
        raise ReductionError(f"reduce={reduce!r} names no reduction")
    return tuple(seen[n] for n in ("stubborn", "symmetry", "sweep") if n in seen)


def for_cli(text: str, formulas: Sequence[str]) -> tuple[Any, ...]:
    """The specs of ``cpn report --reduce TEXT``: stubborn sets keep the verdicts of *formulas*
    (the properties to be checked) when there are any."""
    out = []
    for s in specs(text):
        if isinstance(s, Stubborn) and formulas and not any(isinstance(x, Sweep) for x in specs(text)):
            s = Stubborn(properties=tuple(formulas))
        out.append(s)
    return tuple(out)


def _visible(net: Any, spec: Stubborn) -> frozenset[int] | None:
    """The places the properties read (all of them if one is a Python predicate); ``None`` for deadlocks only."""
    if not spec.properties and not spec.visible:
        return None
    from ..logic.formulas import as_formula, parse
    from .formulas import _Context, _places
    from ..logic.formulas import Dead, Initial, Named, Predicate

    out: set[int] = {net.place_index(v) for v in spec.visible}
    ctx = _Context(Reduction(("stubborn",), (), ""), {}, net)
    for f in spec.properties:
        f = parse(f) if isinstance(f, str) else as_formula(f)
        deadlock = _deadlock_only(net, [f])
        for a in ctx.iter_atoms(f):
            if isinstance(a, (Predicate, Named, Initial)):
                return frozenset(range(len(net.places)))
            if isinstance(a, Dead) and not deadlock:
                # dead under a temporal operator next to other atoms (A[ marked("p0") U dead ]): any element
                # may change whether a marking is dead, so the places it reads are all of them
                return frozenset(range(len(net.places)))
            for name in _places(a):
                out.add(net.place_index(name))
    return frozenset(out)


def _deadlock_only(net: Any, properties: Sequence[Any]) -> bool:
    """Whether every formula of *properties* is one that plain stubborn sets keep
    (``EF phi`` with phi implying dead, ``AG psi`` with not psi implying dead, ...)."""
    from ..logic.formulas import Named, Predicate, as_formula, parse
    from .formulas import _Context, refusal

    plain = Reduction(("stubborn",), ("dead markings",), "")
    ctx = _Context(plain, {}, net)
    for f in properties:
        f = parse(f) if isinstance(f, str) else as_formula(f)
        if any(isinstance(a, (Named, Predicate)) for a in ctx.iter_atoms(f)):
            return False
        if refusal(plain, f, {}, net) is not None:
            return False
    return True


def reduced_state_space(net: Any, reduce: Any, *, max_nodes: int | None = None, max_arcs: int | None = None,
                        max_seconds: float | None = None, stop: Callable | None = None,
                        branching: Any = None, condense: bool = False, progress: bool | None = None,
                        backend: str = "auto") -> Any:
    """Explore *net* with the reductions of *reduce* (see :func:`analysis.state_space`)."""
    chosen = specs(reduce)
    names = tuple(s.name for s in chosen)
    symmetry_only = len(chosen) == 1 and isinstance(chosen[0], Symmetry)
    note = None  # symmetry alone: decided below, once its group is checked (_symmetry_on_kernel)
    if not symmetry_only:
        done = _on_compiled(net, chosen, backend, max_nodes=max_nodes, max_arcs=max_arcs,
                            max_seconds=max_seconds, stop=stop, branching=branching, condense=condense,
                            progress=progress)
        if not isinstance(done, str):
            return done
        note = f"reduce={'+'.join(names)!r} runs on the Python backend: {done}"
    system: Any = net
    stub = sym = None
    visible = None
    proviso = False
    for s in chosen:
        if isinstance(s, Stubborn):
            from .stubborn import StubbornSystem

            visible = _visible(net, s)
            if visible is not None and not s.visible and _deadlock_only(net, s.properties):
                visible = None  # deadlock formulas need neither visible places nor the cycle proviso
            proviso = visible is not None
            if proviso and any(isinstance(x, Sweep) for x in chosen):
                raise ReductionError("the sweep-line forgets the nodes that the cycle proviso of "
                                     "Stubborn(properties=...) compares with; combine the sweep-line with plain "
                                     "'stubborn' (dead markings) only")
            stub = system = StubbornSystem(system, visible=visible, proviso=proviso, level=s.level)
        elif isinstance(s, Symmetry):
            from .symmetry import SymmetrySystem

            if proviso:
                raise ReductionError("Stubborn(properties=...) cannot be combined with symmetry: the cycle proviso "
                                     "compares nodes of the stubborn-set graph, which the quotient replaces by "
                                     "their orbits' representatives; combine symmetry with plain 'stubborn' (dead "
                                     "markings), or check the formulas with reduce='symmetry' alone")
            sym = system = SymmetrySystem(system, s.colour_sets)
            if symmetry_only:
                note = _symmetry_on_kernel(net, sym, backend, dict(stop=stop, branching=branching, condense=condense),
                                           dict(max_nodes=max_nodes, max_arcs=max_arcs, max_seconds=max_seconds,
                                                progress=progress))
                if not isinstance(note, str):
                    return note  # the quotient, explored by the compiled kernel
    sweep = next((s for s in chosen if isinstance(s, Sweep)), None)
    if sweep is not None:
        from .sweep import sweep_line

        if sym is not None:
            raise ReductionError("the sweep-line cannot be combined with symmetry: it keeps no graph, and its "
                                 "bounds would be those of the orbits' representatives; use one of them")

        if stop is not None or branching is not None:
            raise ReductionError("the sweep-line takes no stop predicate or branching option")
        res = sweep_line(system, net, measure=sweep.measure, condense=condense, max_nodes=max_nodes,
                         max_seconds=max_seconds, progress=progress)
        res.reduction = _reduction(net, names, stub, sym, visible, proviso, res.info)
        res.backend_note = note
        return res
    return _breadth_first(net, system, names, stub, sym, visible, proviso, note, max_nodes=max_nodes,
                          max_arcs=max_arcs, max_seconds=max_seconds, stop=stop, branching=branching,
                          condense=condense, progress=progress)


def _breadth_first(net: Any, system: Any, names: tuple, stub: Any, sym: Any, visible: Any, proviso: bool,
                   note: str | None, *, max_nodes: int | None, max_arcs: int | None, max_seconds: float | None,
                   stop: Callable | None, branching: Any, condense: bool, progress: bool | None) -> Any:
    """The reduced graph of the wrapped *system* by the Python backend's breadth-first explorer."""
    info: dict[str, Any] = {}
    from ..explore.bfs import BreadthFirst
    from ..explore.statespace import StateSpace

    t0 = _time.perf_counter()
    bfs = BreadthFirst(system, condense=condense, branching=branching)
    stop_reason = bfs.run(max_nodes=max_nodes, max_arcs=max_arcs, max_seconds=max_seconds, stop=stop,
                          progress=progress)
    status = "Full" if stop_reason is None else "Partial"
    out_start = bfs.out_start if len(bfs.store) else array("i", [0])
    parent_arc = bfs.parent_arc if len(bfs.store) else array("i", [0])
    cls = StateSpace if sym is None else _quotient_class()
    ss = cls(net, bfs.store, bfs.arcs, out_start, parent_arc, status, stop_reason,
             _time.perf_counter() - t0, bfs.condense, frozenset(bfs.cut_nodes))
    ss.backend_note = note
    if sym is not None:
        ss.symmetry = sym
        figures = sym.figures(ss)
        if stub is not None:  # the orbits of a stubborn-set graph: no full counts
            figures = {"full dead markings": figures["full dead markings"]}
        info.update(figures)
    ss.reduction = _reduction(net, names, stub, sym, visible, proviso, info)
    return ss


def _on_compiled(net: Any, chosen: tuple, backend: str, **kw: Any) -> Any:
    """The reduced space explored by the compiled backend, or why not (an error if it was asked for)."""
    names = tuple(s.name for s in chosen)
    if backend != "python" and any(isinstance(s, Stubborn) for s in chosen):
        from .stubborn import check_reducible

        check_reducible(net)  # the reduction's own refusals come first
    if backend == "python":
        return "backend='python' was asked for"
    if len(chosen) > 1 or not isinstance(chosen[0], Stubborn):
        why = (f"the compiled backend runs reduce='stubborn' or reduce='symmetry' alone; {'+'.join(names)!r} needs "
               f"choices per state (a stubborn subset and an orbit representative, or a sweep) that its kernel "
               f"does not combine")
    else:
        why = _compiled_stubborn(net, chosen[0], forced=backend == "compiled", **kw)
        if not isinstance(why, str):
            return why
    if backend == "compiled":
        raise ReductionError(f"backend='compiled' cannot run reduce={'+'.join(names)!r} on net {net.name}: {why} "
                             f"(docs/reductions.md, 'Backends'); use backend='python' or 'auto'")
    return why


def _compiled_stubborn(net: Any, spec: Stubborn, *, forced: bool, **kw: Any) -> Any:
    """The stubborn-set graph of *net* explored by the compiled kernel
    (:mod:`analysis.explore.compiled.stubborn`), or why it cannot be."""
    from types import SimpleNamespace

    from ..explore import compiled

    if spec.level == "transitions":
        return "level='transitions' (dependencies between transition instances) runs on the Python backend"
    why = compiled.why_not(net, stop=kw.pop("stop"), branching=kw.pop("branching"), condense=kw.pop("condense"))
    if why is not None:
        return why
    import numpy as np

    from cpn.unfold import NotUnfoldable, unfold

    from ..explore.compiled.explore import CountOverflow
    from ..explore.compiled.stubborn import stubborn_state_space, why_not_stubborn
    from ..explore.compiled.stubborn_deps import TooManyDependencies, dependencies

    try:
        u = unfold(net)
    except NotUnfoldable as e:
        return str(e)
    why = why_not_stubborn(u)
    if why is not None:
        return why
    visible = _visible(net, spec)
    if visible is not None and not spec.visible and _deadlock_only(net, spec.properties):
        visible = None
    proviso = visible is not None
    slots = None if visible is None else np.flatnonzero(np.isin(u.slot_place, sorted(visible)))
    try:
        deps = dependencies(u, slots)
        ss, stats = stubborn_state_space(net, u, visible_slots=slots, proviso=proviso, deps=deps, **kw)
    except (TooManyDependencies, CountOverflow) as e:
        if forced:
            raise
        return str(e)
    stub = SimpleNamespace(level="bindings", reduced=int(stats[0]), full=int(stats[1]),
                           proviso_expanded=int(stats[2]), level_note=None)
    ss.reduction = _reduction(net, ("stubborn",), stub, None, visible, proviso, {"backend": "compiled"})
    return ss


def _symmetry_on_kernel(net: Any, sym: Any, backend: str, options: dict, limits: dict) -> Any:
    """The quotient of *net* by *sym* on the compiled kernel when *backend* allows and
    it applies, else the note saying why the Python backend runs it (an error when
    *backend* is ``"compiled"``)."""
    if backend == "python":
        return "reduce='symmetry' runs on the Python backend, as asked (backend='python')"
    why, maps, u = _compiled_symmetry(net, sym, **options)
    if why is None:
        from .symmetry_compiled import compiled_quotient

        ss, figures = compiled_quotient(net, sym, maps, u, _quotient_class(), **limits)
        ss.backend_note = None
        ss.reduction = _reduction(net, ("symmetry",), None, sym, None, False, figures)
        return ss
    if backend == "compiled":
        raise ReductionError(f"backend='compiled' cannot run reduce='symmetry' on net {net.name}: {why}")
    return f"reduce='symmetry' runs on the Python backend: {why}"


def _compiled_symmetry(net: Any, sym: Any, **options: Any) -> tuple[str | None, Any, Any]:
    """``(why not, slot maps, unfolding)``: why the compiled kernel cannot explore the
    quotient of *net* by *sym*'s group (``None`` when it can)."""
    from ..explore.compiled import why_not

    why = why_not(net, **options)
    if why is not None:
        return why, None, None
    from .symmetry_compiled import MAX_ORDER, slot_maps

    u = sym.unfolding  # made and checked by SymmetrySystem
    maps = slot_maps(sym, u)
    if maps is None:
        return (f"its symmetry group has {sym.order} elements, more than the {MAX_ORDER} the compiled kernel "
                f"permutes each successor by (the Python backend's canonical form refines instead)"), None, None
    return None, maps, u


_QUOTIENT: Any = None


def _quotient_class() -> Any:
    """:class:`analysis.explore.statespace.StateSpace` whose paths are lifted to real occurrence sequences."""
    global _QUOTIENT
    if _QUOTIENT is None:
        from ..explore.statespace import StateSpace

        class SymmetryQuotient(StateSpace):
            """A symmetry quotient: nodes are orbit representatives; :meth:`path_to`
            gives a real occurrence sequence from the initial marking to a marking
            of node *n*'s orbit (:meth:`lift_path`)."""

            symmetry: Any = None

            def path_to(self, n: int) -> list:
                path = super().path_to(n)
                return self.lift_path(1, self.nodes_in_path(n)[1:], path)[0]

            def lift_path(self, start: int, nodes: list[int], path: list, loop: int | None = None) -> tuple:
                """Lift a path of the quotient (from node *start* through *nodes*, by
                the binding elements *path*) to a real occurrence sequence; a lasso
                (*loop*: where its cycle starts) is unrolled until it returns to the
                same marking.  Returns ``(path, loop)``."""
                sym = self.symmetry
                targets = [self.state(m) for m in nodes]
                s0 = self.state(start)
                if loop is None:
                    return sym.lift(s0, targets, path)[0], None
                pre, states = sym.lift(s0, targets[:loop], path[:loop])
                at = states[-1] if states else s0
                seen = {at: 0}
                cycle: list = []
                for _ in range(max(2, sym.order) + 1):
                    steps, states = sym.lift(at, targets[loop:], path[loop:])
                    cycle += steps
                    at = states[-1]
                    if at in seen:
                        k = seen[at]
                        return pre + cycle, loop + k
                    seen[at] = len(cycle)
                raise ReductionError("symmetry: a cycle of the quotient did not close when lifted")  # pragma: no cover

        _QUOTIENT = SymmetryQuotient
    return _QUOTIENT


def _reduction(net: Any, names: tuple, stub: Any, sym: Any, visible: Any, proviso: bool,
               info: dict) -> Reduction:
    info = dict(info)
    if stub is not None:
        info.update({"stubborn level": stub.level, "nodes reduced": stub.reduced,
                     "nodes fully expanded": stub.full + stub.proviso_expanded,
                     "fully expanded by the proviso": stub.proviso_expanded})
        if stub.level_note:
            info["stubborn level note"] = stub.level_note
        if visible is not None:
            info["visible places"] = tuple(net.places[i].name for i in sorted(visible))
    if sym is not None:
        info.update(sym.describe())
    if "sweep" in names:
        preserves = ["dead markings", "boundedness"]
        if stub is not None:
            preserves = ["dead markings"]
        formulas = "none (the sweep-line keeps no graph)"
    elif stub is not None:
        preserves = ["dead markings"]
        if visible is not None and len(visible) == len(net.places) and sym is None:
            preserves.append("boundedness")
        if proviso:
            formulas = ("LTL without next over the visible places "
                        f"({', '.join(info['visible places']) or 'none'}): AG, EF, AF, EG, A[U], E[U] over "
                        "formulas without temporal operators, and boolean combinations; and the deadlock "
                        "formulas (EF phi, phi implying dead; AG psi, not psi implying dead)")
        else:
            formulas = ("deadlock formulas only: EF phi where phi implies dead, AG psi where not psi "
                        "implies dead (e.g. AG not dead), and boolean combinations")
        if sym is not None:
            formulas += "; over atoms the symmetry keeps"
    else:
        preserves = ["boundedness", "dead markings", "dead transitions", "live transitions"]
        formulas = ("CTL (next and nesting included) over atoms that the permutations keep: dead, marked, "
                    "tokens, enabled, and count of places whose colours are not permuted")
    return Reduction(names, tuple(preserves), formulas, visible, proviso, sym is not None, info)


_UNUSED = (cpn, field)
