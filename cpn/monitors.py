"""Monitors: observers attached to a simulation, and statistics of their data.

A monitor is attached to place and transition instances (by name, as
:meth:`cpn.Net.place` / :meth:`cpn.Net.transition` accept them).  The
:class:`cpn.simulator.Simulator` calls

* ``start(net, state)`` once, before the first step (CPN Tools: *init*);
* ``step(net, binding_element, state)`` after each step of a transition
  instance that concerns the monitor, with the new state (return ``True`` to
  ask the simulator to stop -- breakpoints do);
* ``finish(net, state)`` once, at the end (CPN Tools: *stop*).

Which steps concern a monitor: those of its transition instances, plus those
of every transition instance that changes one of its place instances; with
neither given, every step.  (A transition-enabled breakpoint watches the
transition instances that change the target's input places; in a timed net,
every step, since time alone can enable it.)  Monitors see only immutable
states and binding elements, so they cannot change the model's behaviour.

The kinds are CPN Tools' ones: :class:`Breakpoint` (generic),
:class:`PlaceContentBreakpoint`, :class:`TransitionEnabledBreakpoint`,
:class:`MarkingSize`, :class:`ListLength`,
:class:`CountTransitionOccurrences`, :class:`DataCollection` (generic),
:class:`WriteInFile` and :class:`UserDefined`.  Data collectors keep
:class:`Statistics`.  Their functions take ``(binding_element, state)``
(predicate and observation) or ``state`` (init and stop); an observation of
``None`` is not recorded.

>>> import cpn
>>> from cpn.simulator import Simulator
>>> PH = cpn.colours.index("PH", 1, 3)
>>> p = cpn.var("p", PH)
>>> top = cpn.Module("M")
>>> a = top.place("A", PH, init=PH.all()); b = top.place("B", PH)
>>> go = top.transition("Go")
>>> _ = top.arc(a, go, p); _ = top.arc(go, b, p)
>>> net = cpn.Net(top)
>>> size_b = MarkingSize("B")
>>> moved = CountTransitionOccurrences("Go")
>>> sim = Simulator(net, seed=3, monitors=[size_b, moved])
>>> sim.run().reason
'dead'
>>> size_b.statistics.values, moved.count
((0, 1, 2, 3), 3)
"""

# Long by design: the monitor kinds CPN Tools has (breakpoint, data collector, write-in-file, user-defined, marking size, list length, count transition occurrences, place content) share one observer protocol and its statistics; one module keeps them side by side.

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from typing import IO, Any

from .errors import CPNError
from .state import BindingElement, State

__all__ = [
    "Statistics",
    "Monitor",
    "Breakpoint",
    "PlaceContentBreakpoint",
    "TransitionEnabledBreakpoint",
    "DataCollection",
    "MarkingSize",
    "ListLength",
    "CountTransitionOccurrences",
    "WriteInFile",
    "UserDefined",
    "MonitorError",
    "transition_enabled",
    "STATISTICS",
    "TIMED_STATISTICS",
]

#: The statistics of an untimed data collector, in report order.
STATISTICS = ("count", "sum", "average", "minimum", "maximum", "first", "last", "variance", "std")
#: The statistics of a timed data collector (``average``, ``variance`` and
#: ``std`` are time-weighted; ``weighted_sum`` is the sum of value x duration).
TIMED_STATISTICS = STATISTICS + ("weighted_sum", "interval", "start_time")


class MonitorError(CPNError, ValueError):
    """A monitor that cannot be attached or observed (names the monitor)."""


class Statistics:
    """Running statistics of observed values, untimed or timed.

    Untimed: ``average`` is the arithmetic mean, ``variance`` the sample
    variance (divisor ``count - 1``; ``None`` below two values).

    Timed (CPN Tools' timed statistics): each value is weighted by how long it
    held in model time -- from its observation until the next one, the last
    until the end time (:meth:`close`, else the last observation time).
    ``average`` = ``weighted_sum / interval`` with ``interval`` = end time -
    first observation time; ``variance`` is the time-weighted (population)
    variance.  With a zero interval they fall back to the untimed ones.

    >>> s = Statistics(timed=True)
    >>> for v, t in [(2, 0), (4, 1), (0, 4)]:
    ...     s.add(v, t)
    >>> s.close(5)
    >>> s.count, s.sum, s.mean, s.average, s.weighted_sum, s.interval
    (3, 6, 2.0, 2.8, 14.0, 5)
    """

    __slots__ = ("timed", "keep", "count", "sum", "minimum", "maximum", "first", "last",
                 "_mean", "_m2", "_w", "_wmean", "_ws", "start_time", "last_time", "end_time",
                 "_values", "_times")

    def __init__(self, timed: bool = False, keep: bool = True) -> None:
        self.timed = timed
        self.keep = keep
        self.count = 0
        self.sum: Any = 0
        self.minimum: Any = None
        self.maximum: Any = None
        self.first: Any = None
        self.last: Any = None
        self._mean = 0.0
        self._m2 = 0.0
        self._w = 0.0  # committed weight (timed)
        self._wmean = 0.0
        self._ws = 0.0
        self.start_time: Any = None
        self.last_time: Any = None
        self.end_time: Any = None
        self._values: list = []
        self._times: list = []

    def add(self, value: Any, time: Any = 0) -> None:
        """Record an observation made at model *time*."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise MonitorError(f"statistics need numbers, got {value!r} ({type(value).__name__})") from None
        if self.count:
            if time < self.last_time:
                raise MonitorError(f"observation at time {time} is earlier than the previous one at {self.last_time}")
            if self.timed:
                self._commit(self.last, time - self.last_time)
            self.minimum = min(self.minimum, value)
            self.maximum = max(self.maximum, value)
        else:
            self.minimum = self.maximum = self.first = value
            self.start_time = time
        self.count += 1
        self.sum += value
        d = value - self._mean
        self._mean += d / self.count
        self._m2 += d * (value - self._mean)
        self.last = value
        self.last_time = time
        if self.keep:
            self._values.append(value)
            self._times.append(time)

    def _commit(self, x: Any, w: Any) -> None:
        if w <= 0:
            return
        self._w, self._wmean, self._ws = _west(self._w, self._wmean, self._ws, x, w)

    def close(self, time: Any) -> None:
        """Set the end time of a timed collection (the last value holds until then)."""
        self.end_time = time

    # -- derived ------------------------------------------------------------
    def _weighted(self) -> tuple[float, float, float]:
        w, m, s = self._w, self._wmean, self._ws
        end = self.end_time
        if self.count and end is not None and end > self.last_time:
            w, m, s = _west(w, m, s, self.last, end - self.last_time)
        return w, m, s

    @property
    def interval(self) -> Any:
        """End time minus the first observation time (timed)."""
        if not self.count:
            return None
        end = self.last_time if self.end_time is None or self.end_time < self.last_time else self.end_time
        return end - self.start_time

    @property
    def mean(self) -> float | None:
        """The arithmetic mean of the values (untimed average)."""
        return self._mean if self.count else None

    @property
    def weighted_sum(self) -> float | None:
        """Sum of value x duration held (timed)."""
        if not self.count:
            return None
        w, m, _ = self._weighted()
        return m * w

    @property
    def average(self) -> float | None:
        """Arithmetic mean (untimed) or time-weighted average (timed)."""
        if not self.count:
            return None
        if self.timed:
            w, m, _ = self._weighted()
            if w > 0:
                return m
        return self._mean

    @property
    def time_average(self) -> float | None:
        """The time-weighted average (also for an untimed collection's times)."""
        if not self.count:
            return None
        w, m, _ = self._weighted()
        return m if w > 0 else self._mean

    @property
    def variance(self) -> float | None:
        """Sample variance (untimed) or time-weighted variance (timed)."""
        if self.timed and self.count:
            w, _, s = self._weighted()
            if w > 0:
                return max(s / w, 0.0)
        if self.count < 2:
            return None
        return max(self._m2 / (self.count - 1), 0.0)

    @property
    def std(self) -> float | None:
        """Standard deviation (square root of :attr:`variance`)."""
        v = self.variance
        return None if v is None else math.sqrt(v)

    @property
    def values(self) -> tuple:
        """The observed values (when ``keep``)."""
        return tuple(self._values)

    @property
    def times(self) -> tuple:
        """The model times of the observations (when ``keep``)."""
        return tuple(self._times)

    def as_dict(self) -> dict[str, Any]:
        """``{statistic: value}`` for :data:`STATISTICS` (or :data:`TIMED_STATISTICS`)."""
        names = TIMED_STATISTICS if self.timed else STATISTICS
        return {n: getattr(self, n) for n in names}

    def __repr__(self) -> str:
        kind = "timed " if self.timed else ""
        return f"<{kind}statistics count={self.count} average={self.average} min={self.minimum} max={self.maximum}>"


def _west(w: float, mean: float, s: float, x: Any, wx: Any) -> tuple[float, float, float]:
    """West's weighted incremental mean and sum of squared deviations."""
    w2 = w + wx
    d = x - mean
    mean2 = mean + d * wx / w2
    return w2, mean2, s + wx * d * (x - mean2)


# ----------------------------------------------------------------------
# monitors


def _names(x: str | int | Iterable[str | int] | None) -> tuple:
    if x is None:
        return ()
    if isinstance(x, (str, int)):
        return (x,)
    return tuple(x)


class Monitor:
    """Base of all monitors: a name and the place/transition instances it watches.

    Subclasses override :meth:`start`, :meth:`step` and :meth:`finish`.
    After :meth:`bind`, ``self.net`` is the net, ``self.place_indices`` and
    ``self.transition_indices`` the resolved instances.
    """

    kind = "generic"
    statistics: Statistics | None = None

    def __init__(self, name: str, transitions: Any = None, places: Any = None) -> None:
        if not isinstance(name, str) or not name:
            raise MonitorError(f"a monitor needs a non-empty name, got {name!r}")
        self.name = name
        self.transition_names = _names(transitions)
        self.place_names = _names(places)
        self.net: Any = None
        self.place_indices: tuple[int, ...] = ()
        self.transition_indices: tuple[int, ...] = ()

    def bind(self, net: Any) -> frozenset[int] | None:
        """Resolve the names on *net*; return the transition indices whose steps
        concern this monitor (``None``: every step)."""
        if self.net is not None and self.net is not net:
            raise MonitorError(f"monitor {self.name!r} is already attached to net {self.net.name}; make a new one")
        self.net = net
        try:
            self.place_indices = tuple(net.place_index(p) for p in self.place_names)
            self.transition_indices = tuple(net.transition(t).index for t in self.transition_names)
        except KeyError as e:
            raise MonitorError(f"monitor {self.name!r}: {e.args[0] if e.args else e}") from None
        return self._triggers(net)

    def _triggers(self, net: Any) -> frozenset[int] | None:
        if not self.place_indices and not self.transition_indices:
            return None
        ps = set(self.place_indices)
        out = set(self.transition_indices)
        out.update(t.index for t in net.transitions if t.writes & ps)
        return frozenset(out)

    def tokens(self, state: State, place: str | int | None = None) -> Any:
        """The multiset on a place instance (default: the monitor's first place)."""
        i = self.place_indices[0] if place is None else self.net.place_index(place)
        return state.marking[i]

    def start(self, net: Any, state: State) -> None:
        """Called once before the first step."""

    def step(self, net: Any, be: BindingElement, state: State) -> bool:
        """Called after each step that concerns the monitor; ``True`` asks to stop."""
        return False

    def finish(self, net: Any, state: State) -> None:
        """Called once at the end of the simulation."""

    def __repr__(self) -> str:
        return f"<{self.kind} monitor {self.name!r}>"


class Breakpoint(Monitor):
    """Generic breakpoint: stop when ``predicate(binding_element, state)`` holds."""

    kind = "breakpoint"

    def __init__(self, name: str, predicate: Callable[[BindingElement, State], Any],
                 transitions: Any = None, places: Any = None) -> None:
        super().__init__(name, transitions, places)
        if not callable(predicate):
            raise MonitorError(f"breakpoint {name!r}: predicate must be callable, got {predicate!r}")
        self.predicate = predicate
        self.hits = 0

    def step(self, net: Any, be: BindingElement, state: State) -> bool:
        if self.predicate(be, state):
            self.hits += 1
            return True
        return False


class PlaceContentBreakpoint(Monitor):
    """Stop when a place instance becomes empty (``empty=True``) or not empty."""

    kind = "place content breakpoint"

    def __init__(self, place: str, empty: bool = True, name: str | None = None) -> None:
        super().__init__(name or f"{place} {'empty' if empty else 'not empty'}", places=place)
        self.empty = empty

    def step(self, net: Any, be: BindingElement, state: State) -> bool:
        m = state.marking[self.place_indices[0]]
        return (not m) if self.empty else bool(m)


class TransitionEnabledBreakpoint(Monitor):
    """Stop when a transition instance is enabled (``enabled=True``) or disabled.

    "Enabled" means it has a binding element that may occur now: in a timed
    net, one whose tokens are ready at the current model time; priorities of
    other transition instances are not considered (CPN Tools' test is on the
    transition alone).
    """

    kind = "transition enabled breakpoint"

    def __init__(self, transition: str, enabled: bool = True, name: str | None = None) -> None:
        super().__init__(name or f"{transition} {'enabled' if enabled else 'disabled'}", transitions=transition)
        self.enabled = enabled

    def _triggers(self, net: Any) -> frozenset[int] | None:
        if net.is_timed:
            return None
        reads = net.transitions[self.transition_indices[0]].reads
        return frozenset(t.index for t in net.transitions if t.writes & reads)

    def step(self, net: Any, be: BindingElement, state: State) -> bool:
        return transition_enabled(net, state, self.transition_indices[0]) == self.enabled


def transition_enabled(net: Any, state: State, index: int) -> bool:
    """Whether transition instance *index* has a binding that may occur at ``state.time``."""
    bindings = net._compiled[index].enum(state.marking)
    if not net.is_timed:
        return next(iter(bindings), None) is not None
    now = state.time
    return any(rt <= now for _, rt in bindings)


class DataCollection(Monitor):
    """Generic data collection: after each step that concerns it, if
    ``predicate(be, state)`` holds (default: always), record
    ``observation(be, state)``.  ``init(state)`` and ``stop(state)`` may return
    a value to record at the start and at the end (or ``None``).

    ``timed=True`` makes the statistics time-weighted (CPN Tools' timed
    data collection).  ``keep=False`` keeps only running statistics.
    """

    kind = "data collection"

    def __init__(
        self,
        name: str,
        observation: Callable[[BindingElement, State], Any],
        predicate: Callable[[BindingElement, State], Any] | None = None,
        init: Callable[[State], Any] | None = None,
        stop: Callable[[State], Any] | None = None,
        timed: bool = False,
        transitions: Any = None,
        places: Any = None,
        keep: bool = True,
    ) -> None:
        super().__init__(name, transitions, places)
        for what, f in (("observation", observation), ("predicate", predicate), ("init", init), ("stop", stop)):
            if f is not None and not callable(f):
                raise MonitorError(f"monitor {name!r}: {what} must be callable, got {f!r}")
        self.observation = observation
        self.predicate = predicate
        self.init = init
        self.stop = stop
        self.timed = timed
        self.statistics = Statistics(timed, keep)

    def _record(self, value: Any, time: Any) -> None:
        if value is not None:
            try:
                self.statistics.add(value, time)  # type: ignore[union-attr]
            except MonitorError as e:
                raise MonitorError(f"monitor {self.name!r}: {e}") from None

    def start(self, net: Any, state: State) -> None:
        if self.init is not None:
            self._record(self.init(state), state.time)

    def step(self, net: Any, be: BindingElement, state: State) -> bool:
        if self.predicate is None or self.predicate(be, state):
            self._record(self.observation(be, state), state.time)
        return False

    def finish(self, net: Any, state: State) -> None:
        if self.stop is not None:
            self._record(self.stop(state), state.time)
        self.statistics.close(state.time)  # type: ignore[union-attr]

    @property
    def count(self) -> int:
        return self.statistics.count  # type: ignore[union-attr]


class MarkingSize(DataCollection):
    """The number of tokens on a place instance, observed at the start and
    after each step that changes the place.  Timed statistics in a timed net
    (unless ``timed`` is given), as in CPN Tools."""

    kind = "marking size"

    def __init__(self, place: str, name: str | None = None, timed: bool | None = None, keep: bool = True) -> None:
        super().__init__(name or f"Marking_size_{place}", self._size, places=place, keep=keep,
                         init=lambda state: self.tokens(state).size)
        self._timed_arg = timed

    def bind(self, net: Any) -> frozenset[int] | None:
        timed = net.is_timed if self._timed_arg is None else self._timed_arg
        if timed != self.statistics.timed:  # type: ignore[union-attr]
            self.timed = timed
            self.statistics = Statistics(timed, self.statistics.keep)  # type: ignore[union-attr]
        return super().bind(net)

    def _size(self, be: BindingElement, state: State) -> int:
        return state.marking[self.place_indices[0]].size


class ListLength(DataCollection):
    """The length of the list token on a place instance (which must hold
    exactly one token; lists are tuples).  Untimed statistics unless
    ``timed=True``."""

    kind = "list length"

    def __init__(self, place: str, name: str | None = None, timed: bool = False, keep: bool = True) -> None:
        super().__init__(name or f"List_length_{place}", lambda be, s: self._length(s), places=place,
                         timed=timed, keep=keep, init=self._length)

    def _length(self, state: State) -> int:
        m = state.marking[self.place_indices[0]]
        if m.size != 1:
            raise MonitorError(
                f"list length monitor {self.name!r}: place {self.net.places[self.place_indices[0]].name} "
                f"must hold exactly one list token, it holds {m.size}"
            )
        (token,) = list(m)
        try:
            return len(token)
        except TypeError:
            raise MonitorError(f"list length monitor {self.name!r}: token {token!r} is not a list") from None


class CountTransitionOccurrences(DataCollection):
    """Counts the occurrences of a transition instance: observes 1 each time it
    occurs, so ``count`` and ``sum`` are the number of occurrences."""

    kind = "count transition occurrences"

    def __init__(self, transition: str, name: str | None = None, keep: bool = False) -> None:
        super().__init__(name or f"Count_trans_occur_{transition}", lambda be, s: 1,
                         transitions=transition, keep=keep)

    def _triggers(self, net: Any) -> frozenset[int] | None:
        return frozenset(self.transition_indices)


class WriteInFile(Monitor):
    """Write strings to a file: ``init(state)`` at the start, ``observation(be,
    state)`` after each step where ``predicate`` holds, ``stop(state)`` at the
    end (each may return ``None`` to write nothing; a newline is added)."""

    kind = "write-in-file"

    def __init__(
        self,
        name: str,
        path: str,
        observation: Callable[[BindingElement, State], Any],
        predicate: Callable[[BindingElement, State], Any] | None = None,
        init: Callable[[State], Any] | None = None,
        stop: Callable[[State], Any] | None = None,
        transitions: Any = None,
        places: Any = None,
    ) -> None:
        super().__init__(name, transitions, places)
        self.path = path
        self.observation, self.predicate, self.init, self.stop = observation, predicate, init, stop
        self._f: IO[str] | None = None
        self.lines = 0

    def _write(self, text: Any) -> None:
        if text is not None and self._f is not None:
            self._f.write(f"{text}\n")
            self.lines += 1

    def start(self, net: Any, state: State) -> None:
        self._f = open(self.path, "w", encoding="utf-8")
        if self.init is not None:
            self._write(self.init(state))

    def step(self, net: Any, be: BindingElement, state: State) -> bool:
        if self.predicate is None or self.predicate(be, state):
            self._write(self.observation(be, state))
        return False

    def finish(self, net: Any, state: State) -> None:
        if self._f is None:
            return
        try:
            if self.stop is not None:
                self._write(self.stop(state))
        finally:
            self._f.close()
            self._f = None


class UserDefined(Monitor):
    """A user-defined monitor: ``init(state)`` at the start; after each step
    that concerns it, if ``predicate(be, state)`` holds, ``action(observation(be,
    state))`` (the observation defaults to the binding element); ``stop(state)``
    at the end.  The action may have side effects outside the model (plotting,
    writing); returning ``True`` from ``predicate`` never alters the run."""

    kind = "user-defined"

    def __init__(
        self,
        name: str,
        init: Callable[[State], Any] | None = None,
        predicate: Callable[[BindingElement, State], Any] | None = None,
        observation: Callable[[BindingElement, State], Any] | None = None,
        action: Callable[[Any], Any] | None = None,
        stop: Callable[[State], Any] | None = None,
        transitions: Any = None,
        places: Any = None,
    ) -> None:
        super().__init__(name, transitions, places)
        self.init, self.predicate, self.observation, self.action, self.stop = init, predicate, observation, action, stop

    def start(self, net: Any, state: State) -> None:
        if self.init is not None:
            self.init(state)

    def step(self, net: Any, be: BindingElement, state: State) -> bool:
        if self.predicate is None or self.predicate(be, state):
            value = be if self.observation is None else self.observation(be, state)
            if self.action is not None:
                self.action(value)
        return False

    def finish(self, net: Any, state: State) -> None:
        if self.stop is not None:
            self.stop(state)
