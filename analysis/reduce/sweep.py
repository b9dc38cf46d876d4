"""The sweep-line method: explore in order of progress, forget what is behind.

:func:`sweep_line` explores a transition system (a net, or a reduced system
of :mod:`analysis.reduce`) in order of a **progress measure**, a function
of states that arcs seldom decrease: by default the model time of a timed
net, which no occurrence decreases (Christensen, Kristensen and Mailund,
*A Sweep-Line Method for State Space Exploration*, TACAS 2001).  The states
whose progress value is smaller than every unexpanded state's can never be
reached again by an arc that keeps or increases progress, so they are
deleted: the states stored at any moment are the layer being expanded and
the layers ahead of it.

An arc that *decreases* the measure (a regress arc; never for model time)
makes its target **persistent**: it is kept for good and starts a further
sweep once the current one ends (the generalised sweep-line, Kristensen and
Mailund 2002).  Then a state may be expanded in more than one sweep, and
the node and arc counts are those of the expansions (an upper bound on the
state space's), which the result says.

States are kept as keys of a state store (:class:`analysis.explore.store.StateStore`:
one interned multiset id per place), which is rebuilt with the live states
only when it holds more than twice the multisets they can use, so that the
multisets of forgotten states are freed too.

The dead markings are kept compactly (:class:`DeadMarkings`): each as a
record of per-place numbers of the distinct multisets of dead markings
(kept once, as canonical bytes) or the bytes themselves for a place whose
multisets seldom repeat, appended to one buffer with an 8-byte offset per
marking, and once the buffer holds :data:`SPILL_BYTES`, spilled to a
temporary file.  So the peak memory is that of the
widest window of layers plus a few bytes per dead marking, and the
multisets of forgotten states are freed even when they made a dead marking.

What it keeps: the dead markings (every one is found, each reported once)
and the boundedness section (integer and multiset bounds, updated at every
state).  It keeps no graph, so home, liveness of transitions, fairness and
CTL are refused.

>>> from models.classic.timed_protocol import net
>>> tp = net(packets=("a", "b"), net_delay=(25, 26), success=10)
>>> res = sweep_line(tp, tp)
>>> res.num_nodes, len(res.dead_states()), res.peak_stored < res.num_nodes
(56, 12, True)
"""

from __future__ import annotations

import hashlib
import heapq
import tempfile
import time as _time
from array import array
from collections.abc import Callable, Iterator
from typing import Any

from cpn import MultiSet, State
from cpn.encoding import Reader, decode_multiset, encode_value, retyper, write_uint

from .errors import ReductionError, ReductionRefused

__all__ = ["sweep_line", "SweepLineResult", "DeadMarkings", "SPILL_BYTES"]

#: dead markings' bytes kept in memory before they are spilled to a temporary file
SPILL_BYTES = 8 << 20
#: a place's multisets in dead markings are numbered until this many, then only while they repeat
_NUMBER_FROM = 256

#: the store is rebuilt once it holds more multisets than SLACK + FACTOR x (live states x places)
_REBUILD_SLACK = 256
_REBUILD_FACTOR = 2


class DeadMarkings:
    """The dead markings a sweep found, compactly, in the order found, each once.

    Each place's multisets are numbered as they first occur in a dead
    marking (their canonical bytes, :meth:`analysis.explore.store.PlaceTable.encoding`,
    kept once); a dead marking is then a record of one varint per place and
    its time, appended to one buffer (with an 8-byte offset per marking).
    A place whose multisets seldom repeat (more than :data:`_NUMBER_FROM`
    numbered, more than one new per two dead markings) has its further new
    multisets written into the records instead (a 0, the length, the bytes).
    Once the buffer holds *spill_bytes* it is written to a temporary file, so
    the memory they take is a few bytes a marking, at most *spill_bytes* of
    records, and the distinct multisets of dead markings.  A marking is
    decoded (:func:`cpn.encoding.decode_multiset`) when asked for.
    Duplicates can only arise when a later sweep (after regress arcs) expands
    a state again: from the second sweep on, a set of 16-byte digests of the
    records finds them.
    """

    def __init__(self, net: Any, spill_bytes: int | None = None) -> None:
        self._places = len(net.places)
        self._retype = [retyper(p.colour_set) for p in net.places]
        self.spill_bytes = SPILL_BYTES if spill_bytes is None else spill_bytes
        self._starts = array("Q")
        self._buf = bytearray()
        self._file: Any = None          # a temporary file holding bytes 0 .. _in_file - 1
        self._in_file = 0
        self._seen: set[bytes] | None = None
        self._ids: list[dict[bytes, int]] = [{} for _ in range(self._places)]   # per place: code -> id
        self._codes: list[list[bytes]] = [[] for _ in range(self._places)]      # per place: id -> code
        self._inline = [False] * self._places   # a place whose multisets are written into the records

    def __len__(self) -> int:
        return len(self._starts)

    @property
    def spilled(self) -> int:
        """Bytes written to the temporary file (0: all in memory)."""
        return self._in_file

    def check_duplicates(self) -> None:
        """From now on, skip markings already kept (a later sweep may find one again)."""
        if self._seen is None:
            self._seen = {hashlib.blake2b(c, digest_size=16).digest() for c in self.codes()}

    def add_key(self, store: Any, key: tuple) -> None:
        """Keep the state of *key* in *store* (a dead marking)."""
        rec = bytearray()
        n = len(self._starts)
        for p, (table, j) in enumerate(zip(store.tables, key[:-1])):
            code = table.encoding(j)
            ids = self._ids[p]
            i = ids.get(code)
            if i is None and not self._inline[p]:
                if len(ids) >= _NUMBER_FROM and 2 * len(ids) > n:
                    self._inline[p] = True       # this place's multisets seldom repeat: write them out
                else:
                    i = ids[code] = len(ids)
                    self._codes[p].append(code)
            if i is None:
                rec.append(0)
                write_uint(len(code), rec)
                rec += code
            else:
                write_uint(i + 1, rec)
        rec += encode_value(key[-1])
        self.add(bytes(rec))

    def add(self, code: bytes) -> None:
        """Keep the record *code* (see :meth:`add_key`)."""
        if self._seen is not None:
            d = hashlib.blake2b(code, digest_size=16).digest()
            if d in self._seen:
                return
            self._seen.add(d)
        self._starts.append(self._in_file + len(self._buf))
        self._buf += code
        if len(self._buf) >= self.spill_bytes:
            if self._file is None:
                self._file = tempfile.TemporaryFile(prefix="cpn-sweep-dead-")
            self._file.seek(self._in_file)
            self._file.write(self._buf)
            self._in_file += len(self._buf)
            self._buf = bytearray()

    def _end(self, i: int) -> int:
        return self._starts[i + 1] if i + 1 < len(self._starts) else self._in_file + len(self._buf)

    def code(self, i: int) -> bytes:
        """The record of dead marking *i* (from 0)."""
        start, end = self._starts[i], self._end(i)
        if start >= self._in_file:
            return bytes(self._buf[start - self._in_file:end - self._in_file])
        self._file.seek(start)
        return self._file.read(end - start)

    def codes(self) -> Iterator[bytes]:
        """The records of every dead marking, in order (the file read in one pass)."""
        n = len(self._starts)
        i = 0
        if self._file is not None:
            self._file.seek(0)
            data = self._file.read(self._in_file)
            while i < n and self._starts[i] < self._in_file:
                yield data[self._starts[i] - 0:self._end(i)]
                i += 1
        base = self._in_file
        buf = bytes(self._buf)
        while i < n:
            yield buf[self._starts[i] - base:self._end(i) - base]
            i += 1

    def _decode(self, rec: bytes, cache: dict) -> State:
        r = Reader(rec)
        marking = []
        for p in range(self._places):
            i = r.varint()
            if not i:
                marking.append(decode_multiset(r.raw(r.varint()), self._retype[p]))
                continue
            m = cache.get((p, i))
            if m is None:
                m = cache[(p, i)] = decode_multiset(self._codes[p][i - 1], self._retype[p])
            marking.append(m)
        return State(tuple(marking), r.value())

    def state(self, i: int) -> State:
        """Dead marking *i* (from 0), decoded."""
        return self._decode(self.code(i), {})

    def __iter__(self) -> Iterator[State]:
        cache: dict = {}   # the markings decoded share their multisets, as in a store
        for c in self.codes():
            yield self._decode(c, cache)

    def nbytes(self) -> int:
        """Bytes held in memory: the records' buffer and offsets, and the distinct multisets' codes
        (not counting the objects' own overhead, or the digests of a later sweep)."""
        return (len(self._buf) + self._starts.itemsize * len(self._starts)
                + sum(len(c) for codes in self._codes for c in codes))

    def __getstate__(self) -> dict:
        d = dict(self.__dict__)
        d["_buf"] = bytearray(b"".join(self.codes()))
        d["_file"], d["_in_file"] = None, 0
        return d


class SweepLineResult:
    """What a sweep-line run found (there is no graph: nodes were forgotten).

    Attributes
    ----------
    net : cpn.Net
    status : str
        ``"Full"`` or ``"Partial"`` (a stop option ended the run).
    stop_reason : str or None
    num_nodes, num_arcs : int
        States expanded and arcs followed (exact when ``regress_arcs == 0``).
    peak_stored : int
        The most states stored at once (the widest window of layers, plus
        the persistent states).
    layers : int
        Distinct progress values swept.
    widest_layer : int
        The most states with one progress value.
    regress_arcs : int
        Arcs that decreased the progress measure.
    sweeps : int
    seconds : float
    reduction : analysis.reduce.Reduction
    """

    backend = "python"
    backend_note: str | None = None
    reduction: Any = None

    def __init__(self, net: Any) -> None:
        self.net = net
        self.status = "Full"
        self.stop_reason: str | None = None
        self.num_nodes = self.num_arcs = 0
        self.peak_stored = 0
        self.layers = self.widest_layer = 0
        self.regress_arcs = 0
        self.sweeps = 0
        self.rebuilds = 0
        self.seconds = 0.0
        self.condensed = False
        self._dead = DeadMarkings(net)
        self._bounds: Any = None
        self.info: dict[str, Any] = {}

    @property
    def exact(self) -> bool:
        """Whether ``num_nodes`` / ``num_arcs`` are the state space's (no state expanded twice)."""
        return self.regress_arcs == 0

    def dead_states(self) -> list[State]:
        """The dead markings, in the order found (each once)."""
        return list(self._dead)

    def dead_markings(self) -> list[int]:
        """The dead markings as numbers ``1 .. k`` in the order found (see :meth:`dead_states`)."""
        return list(range(1, len(self._dead) + 1))

    def state(self, n: int) -> State:
        """Dead marking number *n* (from 1): the only states a sweep keeps."""
        k = len(self._dead)
        if not (isinstance(n, int) and 1 <= n <= k):
            from cpn import UnknownElementError

            raise UnknownElementError(f"the sweep-line keeps the dead markings only: they are 1..{k}, "
                                      f"not {n!r}")
        return self._dead.state(n - 1)

    def boundedness(self) -> Any:
        """The boundedness section (:class:`analysis.report.Boundedness`)."""
        return self._bounds.section()

    # -- the report hooks (analysis.reduce.report) ------------------------------------------
    def sweep_section(self, name: str) -> Any:
        if name == "boundedness":
            return self.boundedness()
        if name == "liveness":
            self.reduction.require("dead transitions")
        self.reduction.require(name)
        raise AssertionError(name)  # pragma: no cover - require raised

    def sweep_report(self, properties: Any = ()) -> Any:
        from ..report.sections import Statistics, marking_text
        from .report import ReducedReport, Refused

        r = self.reduction
        refused = []
        for p in (properties.items() if hasattr(properties, "items") else
                  [(None, p) for p in ([properties] if isinstance(properties, str) else properties)]):
            name, f = p
            text = f if isinstance(f, str) else getattr(getattr(f, "formula", f), "pretty", lambda: str(f))()
            refused.append(((f"{name}: " if name else "") + text, r.short("CTL")))
        st = Statistics(self.num_nodes, self.num_arcs, self.seconds, self.status, None, None, None,  # type: ignore
                        self.stop_reason, "python", self.backend_note)

        def no(section: str, what: str) -> Refused:
            try:
                r.require(section)
            except ReductionRefused:
                return Refused(section, r.short(what))
            raise AssertionError(section)  # pragma: no cover

        dead = tuple(self.dead_markings())
        texts = {n: marking_text(self, n) for n in dead[:20]}  # type: ignore[arg-type]
        extra = {"Peak states stored": self.peak_stored, "Layers (progress values)": self.layers,
                 "Widest layer": self.widest_layer, "Regress arcs": self.regress_arcs, "Sweeps": self.sweeps}
        if not self.exact:
            extra["Note"] = "regress arcs: states may be counted in more than one sweep"
        return ReducedReport(self.net.name, r, st, self.boundedness(), no("home", "the home markings"), dead,
                             texts, no("dead transitions", "the dead transition instances"),
                             no("live transitions", "the live transition instances"), len(self.net.transitions),
                             no("fairness", "fairness"), None, None, (), tuple(refused), extra)

    def __repr__(self) -> str:
        why = f" ({self.stop_reason})" if self.stop_reason else ""
        return (f"<sweep-line of {self.net.name}: {self.num_nodes} nodes, {self.num_arcs} arcs, peak "
                f"{self.peak_stored} stored, {len(self._dead)} dead markings, {self.status}{why}>")


class _Bounds:
    """Integer and multiset bounds per place, updated state by state."""

    def __init__(self, net: Any) -> None:
        self.net = net
        P = len(net.places)
        self.last: list[Any] = [None] * P
        self.up: list[dict] = [{} for _ in range(P)]
        self.low: list[dict | None] = [None] * P
        self.hi = [0] * P
        self.lo: list[int | None] = [None] * P
        self.per_marking = 0

    def add(self, marking: tuple) -> None:
        total = 0
        last = self.last
        for p, m in enumerate(marking):
            n = m.size
            total += n
            if m is last[p]:
                continue
            last[p] = m
            if n > self.hi[p]:
                self.hi[p] = n
            lo = self.lo[p]
            if lo is None or n < lo:
                self.lo[p] = n
            items = dict(m.items())
            up = self.up[p]
            for v, c in items.items():
                if c > up.get(v, 0):
                    up[v] = c
            low = self.low[p]
            if low is None:
                self.low[p] = items
            elif low:
                self.low[p] = {v: min(c, items.get(v, 0)) for v, c in low.items() if items.get(v, 0)}
        if total > self.per_marking:
            self.per_marking = total

    def section(self) -> Any:
        from ..report.sections import Boundedness, _text

        net = self.net
        integer, upper, lower = {}, {}, {}
        in_place = 0
        for p in net.places:
            i = p.index
            integer[p.name] = (self.hi[i], self.lo[i] or 0)
            upper[p.name] = MultiSet(self.up[i])
            lower[p.name] = MultiSet(self.low[i] or {})
            if self.up[i]:
                in_place = max(in_place, max(self.up[i].values()))
        order = sorted(integer)
        cs = {p.name: p.colour_set for p in net.places}
        return Boundedness({k: integer[k] for k in order}, {k: upper[k] for k in order},
                           {k: lower[k] for k in order}, in_place, self.per_marking,
                           {k: _text(upper[k], cs[k]) for k in order}, {k: _text(lower[k], cs[k]) for k in order})


def sweep_line(system: Any, net: Any, *, measure: Callable[[State], Any] | None = None, condense: bool = False,
               max_nodes: int | None = None, max_seconds: float | None = None,
               progress: bool | None = None) -> SweepLineResult:
    """Explore *system* (whose states are those of *net*) with the sweep-line.

    *measure* is the progress measure (default: the model time of a timed
    net); see the module docstring.
    """
    # Long by design: the sweep-line's one loop: layers by progress value, garbage collection of passed layers, dead markings and bounds kept as it goes.
    user_measure = measure
    if measure is None:
        if not getattr(net, "is_timed", False):
            raise ReductionError(
                f"the sweep-line needs a progress measure: net {net.name} is untimed, so it has no model time "
                f"to sweep by; pass reduce=Sweep(measure=lambda state: ...), a value that arcs seldom decrease")
        if condense:
            raise ReductionError(
                "the sweep-line sweeps by model time, and time condensation (condense=True) sets every state's "
                "time to 0; explore without condense, or give a measure of your own (Sweep(measure=...))")

        def measure(state: State) -> Any:
            return state[1]
    elif not callable(measure):
        raise ReductionError(f"the sweep-line's measure must be a function of states, got {measure!r}")
    res = SweepLineResult(net)
    res.condensed = bool(condense and net.is_timed)
    bounds = res._bounds = _Bounds(net)
    t0 = _time.perf_counter()
    deadline = None if max_seconds is None else t0 + max_seconds
    # States are kept as keys of a state store (one interned multiset id per place), as in full
    # exploration; the store is rebuilt with the live states only once it holds many more
    # multisets than they use, so that the multisets of forgotten states go too.
    from ..explore.store import StateStore

    store = StateStore.for_net(net)
    s0 = system.initial_state
    if res.condensed:
        s0 = system.condense(s0)
    successor_keys = system.successor_keys
    dead = res._dead
    persistent: set[tuple] = set()
    roots = [store.key(s0, add=True)]
    widths: dict[Any, int] = {}
    timed_default = user_measure is None

    def value(k: tuple) -> Any:
        if timed_default:
            return k[-1]
        s = store.state(k)
        try:
            return measure(s)
        except Exception as e:  # noqa: BLE001 -- the user's measure, reported with the state
            raise ReductionError(f"the sweep-line's progress measure raised {type(e).__name__}: {e} for the "
                                 f"state {net.format_state(s) if hasattr(net, 'format_state') else s!r}") from e

    expanded = arcs = 0
    stop = None
    rebuild_at = _REBUILD_SLACK
    while roots and stop is None:
        res.sweeps += 1
        if res.sweeps > 1:  # a state may be expanded again: keep each dead marking once
            dead.check_duplicates()
        stored: dict[tuple, Any] = {}
        layers: dict[Any, list[tuple]] = {}
        heap: list = []
        seq = 0
        for s in roots:
            if s not in stored:
                v = value(s)
                stored[s] = v
                if v not in layers:
                    layers[v] = []
                    heapq.heappush(heap, (v, seq))
                    seq += 1
                layers[v].append(s)
        roots = []
        while heap and stop is None:
            v, _ = heapq.heappop(heap)
            layer = layers.pop(v)
            i = 0
            while i < len(layer):  # the layer grows with successors of the same progress value
                s = layer[i]
                i += 1
                if max_nodes is not None and expanded >= max_nodes:
                    stop = "max_nodes"
                    break
                marking = store.marking(s)
                out = successor_keys(marking, s, store, res.condensed)
                expanded += 1
                arcs += len(out)
                bounds.add(marking)
                if not out:
                    dead.add_key(store, s)
                for _, s2 in out:
                    if s2 in stored:
                        continue
                    v2 = value(s2)
                    if v2 < v:
                        res.regress_arcs += 1
                        if s2 not in persistent:
                            persistent.add(s2)
                            roots.append(s2)
                        continue
                    stored[s2] = v2
                    if v2 == v:
                        layer.append(s2)
                    else:
                        lay = layers.get(v2)
                        if lay is None:
                            lay = layers[v2] = []
                            try:
                                heapq.heappush(heap, (v2, seq))
                            except TypeError:
                                raise ReductionError(f"the sweep-line's progress values must be comparable; got "
                                                     f"{v!r} and {v2!r}") from None
                            seq += 1
                        lay.append(s2)
                n_stored = len(stored) + len(persistent)
                if n_stored > res.peak_stored:
                    res.peak_stored = n_stored
                if deadline is not None and not (expanded & 255) and _time.perf_counter() >= deadline:
                    stop = "max_seconds"
                    break
            res.layers += 1
            widths[v] = widths.get(v, 0) + len(layer)
            if stop is None:
                for s in layer:  # the sweep-line passes: forget the layer
                    del stored[s]
                live = len(stored) + len(persistent) + len(roots)
                limit = rebuild_at + _REBUILD_FACTOR * live * max(1, len(store.tables))
                if sum(len(t) for t in store.tables) > limit:
                    store, stored, layers, persistent, roots = _rebuild(net, store, stored, layers, persistent,
                                                                        roots)
                    rebuild_at = _REBUILD_SLACK + sum(len(t) for t in store.tables)
                    res.rebuilds += 1
    res.num_nodes, res.num_arcs = expanded, arcs
    res.widest_layer = max(widths.values(), default=0)
    res.seconds = _time.perf_counter() - t0
    if stop is not None:
        res.status, res.stop_reason = "Partial", stop
    res.info = {"peak states stored": res.peak_stored, "widest layer": res.widest_layer,
                "layers": res.layers, "regress arcs": res.regress_arcs, "sweeps": res.sweeps,
                "store rebuilds": res.rebuilds,
                "dead markings kept": f"{len(dead)} ({dead.nbytes():,} bytes in memory"
                                      + (f", {dead.spilled:,} in a temporary file)" if dead.spilled else ")"),
                "counts exact": res.exact}
    return res


def _rebuild(net: Any, store: Any, stored: dict, layers: dict, persistent: set, roots: list) -> tuple:
    """A new store holding only the live states' multisets, and the live states re-keyed in it."""
    from ..explore.store import StateStore

    new = StateStore.for_net(net)
    remap: dict[tuple, tuple] = {}

    def rekey(k: tuple) -> tuple:
        k2 = remap.get(k)
        if k2 is None:
            k2 = remap[k] = new.key(store.state(k), add=True)  # type: ignore[assignment]
        return k2  # type: ignore[return-value]

    stored2 = {rekey(k): v for k, v in stored.items()}
    layers2 = {v: [rekey(k) for k in lay] for v, lay in layers.items()}
    return new, stored2, layers2, {rekey(k) for k in persistent}, [rekey(k) for k in roots]
