"""Flattening a module hierarchy into place instances and transition instances.

Instances are named as CPN Tools shows them: ``Module'Place k`` where *k* is
the instance number of the module (numbered from 1 in depth-first order from
the top module).  A port place is the same place instance as its socket; all
places of one fusion set are one place instance (named after the first
member met).

>>> from cpn import colours, Module
>>> N = colours.integer("N")
>>> sub = Module("Sub")
>>> _ = sub.place("In", N, port="in")
>>> top = Module("Top")
>>> s = top.place("S", N, init=[1])
>>> _ = top.substitute("A", sub, {"In": s})
>>> _ = top.substitute("B", sub, {"In": s})
>>> flat = flatten(top)
>>> [p.name for p in flat.places], sorted(flat.aliases)
(["Top'S 1"], ["Sub'In 1", "Sub'In 2", "Top'S 1"])
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from .colours import ColourSet
from .errors import HierarchyError, ModelError
from .module import Module, Place, Transition
from .multiset import MultiSet

__all__ = ["FlatPlace", "FlatArc", "FlatTransition", "FlatNet", "flatten", "same_colour_set"]


@dataclass(eq=False)
class FlatPlace:
    index: int
    name: str
    colour_set: ColourSet
    init: MultiSet
    module: str
    instance: int
    members: list[str] = field(default_factory=list)


@dataclass(eq=False)
class FlatArc:
    kind: str
    place: int
    inscription: Any = None
    delay: Any = None
    weight: int = 1


@dataclass(eq=False)
class FlatTransition:
    index: int
    name: str
    decl: Transition
    module: Module
    instance: int
    arcs: list[FlatArc] = field(default_factory=list)


@dataclass(eq=False)
class FlatNet:
    top: Module
    places: list[FlatPlace]
    transitions: list[FlatTransition]
    aliases: dict[str, int]
    transition_aliases: dict[str, int]


def same_colour_set(a: ColourSet, b: ColourSet) -> bool:
    """Whether two colour sets are the same for a port/socket or fusion pairing."""
    if a is b:
        return True
    return a.name == b.name and a.describe() == b.describe() and a.timed == b.timed and type(a) is type(b)


def flatten(top: Module) -> FlatNet:
    """Flatten the hierarchy under *top* into instances."""
    # Long by design: one walk over the module tree; its steps share the instance maps being built.
    if not isinstance(top, Module):
        raise ModelError(f"expected a Module as the top of the net, got {top!r}")
    places: list[FlatPlace] = []
    transitions: list[FlatTransition] = []
    aliases: dict[str, int] = {}
    taliases: dict[str, int] = {}
    fusion: dict[str, tuple[int, Place]] = {}
    counters: dict[str, int] = {}
    module_of_name: dict[str, Module] = {}

    def visit(module: Module, portmap: dict[str, int], stack: list[tuple[Module, str]]) -> None:
        for m, _ in stack:
            if m is module:
                path = " -> ".join(f"{mm.name}" for mm, _ in stack) + f" -> {module.name}"
                raise HierarchyError(f"module {module.name} contains itself: {path}")
        other = module_of_name.get(module.name)
        if other is not None and other is not module:
            raise HierarchyError(f"two different modules are both named {module.name!r}; module names must be unique")
        module_of_name[module.name] = module
        counters[module.name] = k = counters.get(module.name, 0) + 1
        local: dict[str, int] = {}
        for pl in module.places:
            iname = f"{module.name}'{pl.name} {k}"
            if pl.port and pl.name in portmap:
                idx = portmap[pl.name]
                places[idx].members.append(iname)
            elif pl.fusion is not None:
                if pl.fusion in fusion:
                    idx, first = fusion[pl.fusion]
                    if not same_colour_set(first.colour_set, pl.colour_set):
                        raise HierarchyError(
                            f"fusion set {pl.fusion!r}: place {module.name}'{pl.name} has colour set "
                            f"{pl.colour_set.name}, but {first.module.name}'{first.name} has {first.colour_set.name}"
                        )
                    if pl.init and places[idx].init != pl.init:
                        if places[idx].init:
                            raise HierarchyError(
                                f"fusion set {pl.fusion!r}: places {first.module.name}'{first.name} and "
                                f"{module.name}'{pl.name} have different initial markings "
                                f"({places[idx].init!r} and {pl.init!r})"
                            )
                        places[idx].init = pl.init
                    places[idx].members.append(iname)
                else:
                    idx = len(places)
                    places.append(FlatPlace(idx, iname, pl.colour_set, pl.init, module.name, k, [iname]))
                    fusion[pl.fusion] = (idx, pl)
            else:
                idx = len(places)
                places.append(FlatPlace(idx, iname, pl.colour_set, pl.init, module.name, k, [iname]))
            local[pl.name] = idx
            aliases[iname] = idx
        instances: dict[int, list[FlatArc]] = {}  # id of a transition of the module -> its instance's arcs
        for tr in module.transitions:
            iname = f"{module.name}'{tr.name} {k}"
            ft = FlatTransition(len(transitions), iname, tr, module, k)
            transitions.append(ft)
            taliases[iname] = ft.index
            instances[id(tr)] = ft.arcs
        for arc in module.arcs:
            fas = instances.get(id(arc.transition))
            if fas is None:  # a transition object the module did not make: found by its name
                fas = transitions[taliases[f"{module.name}'{arc.transition.name} {k}"]].arcs
            fas.append(FlatArc(arc.kind, local[arc.place.name], arc.inscription, arc.delay, arc.weight))
        for sub in module.substitutions:
            submap: dict[str, int] = {}
            for port in sub.submodule.ports:
                socket = sub.assignment.get(port.name)
                where = f"substitution transition {module.name}'{sub.name} (module {sub.submodule.name})"
                if socket is None:
                    raise HierarchyError(
                        f"{where}: port {sub.submodule.name}'{port.name} ({port.port}) has no socket; "
                        f"assign it to a place of {module.name}"
                    )
                if not same_colour_set(socket.colour_set, port.colour_set):
                    raise HierarchyError(
                        f"{where}: socket {module.name}'{socket.name} has colour set {socket.colour_set.describe()}, "
                        f"but port {sub.submodule.name}'{port.name} has {port.colour_set.describe()}"
                    )
                submap[port.name] = local[socket.name]
            visit(sub.submodule, submap, stack + [(module, sub.name)])

    visit(top, {}, [])
    return FlatNet(top, places, transitions, aliases, taliases)
