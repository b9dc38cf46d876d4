"""The simulator's machine-code kernel: random runs over a net's unfolding (numba).

For an untimed net whose places have finite colour sets, :func:`cpn.unfold.unfold`
lists every binding element that can ever be enabled with its demand and
effect on the (place, colour) counters.  :class:`KernelNet` adds what a
simulator needs and the state-space explorer does not:

* a **dependency index** over the counters: counter -> the unfolded binding
  elements that demand it (or whose inhibitor arc covers it), so that after a
  step only those are re-checked;
* per unfolded binding element, its occurrence as the **sequence** of counter
  changes that the Python backend's ``apply`` makes (per place: what the input
  arcs take, in arc order, then what the output arcs put), not just the net
  effect -- so that the kernel can keep, per counter, the *insertion stamp*
  the token got when it last entered its place's dict;
* per unfolded binding element, its **enumeration key**: the counters of the
  tokens the transition's binding plan matches (its nested loops over the
  distinct tokens of input places, in dict order) and the rank of its free
  variables' values.  Ordered by the stamps of those counters, then the rank,
  the enabled binding elements of a transition come in the order the Python
  backend's ``enum`` yields them.

With that the kernel makes exactly the choices of
:meth:`cpn.simulator.Simulator._loop_reference` for the same random numbers:
*r* = ``int(random() * n)`` picks the *r*-th enabled binding element in the
Python order (transition instances by index, bindings in enumeration order).
The random numbers are Python's own: the kernel runs MT19937 on the state of
the simulator's :class:`random.Random` (``getstate``/``setstate``) and makes
``random()`` as CPython does (53 bits from two 32-bit draws), so a seed gives
the same run on every backend and the stream goes on where it stopped.

Inscriptions are evaluated once per binding when the net is unfolded, which
assumes what the compiled state-space backend assumes: they are functions of
the binding.  A net whose inscriptions draw random numbers
(:func:`cpn.simulator.current_random`) is detected while it is unfolded and
left to the Python path.

numba is imported when a kernel is first built, not with :mod:`cpn`.
"""

from __future__ import annotations

import random
import weakref
from typing import Any

import numpy as np

from .errors import CPNError
from .inscriptions import Pattern, Tuple, Var, parameters
from .multiset import MultiSet

__all__ = ["KernelNet", "KernelState", "kernel_net", "NotSimulable"]

#: the most unfolded binding elements the simulator unfolds a net into
MAX_ELEMENTS = 1 << 18
_MEMO_LIMIT = 1 << 16  # multisets remembered per net by KernelState.sync

_CACHE: "weakref.WeakKeyDictionary[Any, Any]" = weakref.WeakKeyDictionary()

# the order of the packed arrays (cpn._sim_jit.STATIC / DYNAMIC; repeated here so that
# building a KernelNet does not import numba)
_STATIC = ("tr_of", "tr_lo", "tr_n", "tr_group", "grp_ptr", "grp_tr",
           "pre_ptr", "pre_slot", "pre_count", "inh_ptr", "inh_lo", "inh_hi", "inh_weight",
           "rst_ptr", "rst_lo", "rst_hi", "op_ptr", "op_slot", "op_delta",
           "dep_ptr", "dep_u", "nkey", "key_slot", "free_rank", "slot_place")
_DYNAMIC = ("counts", "stamps", "clock", "enabled", "en_list", "en_pos", "en_cnt", "grp_cnt",
            "mark", "epoch", "dirty", "tmp")


class NotSimulable(CPNError):
    """The net cannot run on the kernel; the message says why."""


class _Drew(Exception):
    pass


class _NoDraws(random.Random):
    """A random source that refuses to be drawn from (finds inscriptions that draw)."""

    drawn = False

    def random(self) -> float:  # type: ignore[override]
        self.drawn = True
        raise _Drew("an inscription draws random numbers")

    def getrandbits(self, k: int) -> int:  # type: ignore[override]
        self.drawn = True
        raise _Drew("an inscription draws random numbers")


def kernel_net(net: Any) -> "KernelNet":
    """The :class:`KernelNet` of *net*, built once per net, or :class:`NotSimulable`."""
    return per_net(_CACHE, net, KernelNet)


def per_net(cache: Any, net: Any, build: Any) -> Any:
    """``build(net)``, kept in the weak *cache* with the net (a refusal too: raised again
    without building again); an unhashable net is built every time."""
    try:
        got = cache.get(net)
    except TypeError:
        got = None
    if got is None:
        try:
            got = build(net)
        except NotSimulable as e:
            got = e
        try:
            cache[net] = got
        except TypeError:
            pass
    if isinstance(got, NotSimulable):
        raise got
    return got


def _value(term: Any, binding: dict) -> Any:
    if isinstance(term, Var):
        return binding[term.name]
    if isinstance(term, Tuple):
        return tuple(_value(i, binding) for i in term.items)
    return term.value  # Const


def _tokens(term: Any, k: int, binding: dict) -> list[tuple[Any, int]]:
    """The ``(value, count)`` an arc term moves, in the order the generated code moves them."""
    if isinstance(term, Pattern):
        return [(_value(term, binding), k)]
    r = term(*[binding[p] for p in parameters(term)])
    if isinstance(r, MultiSet):
        return [(v, n * k) for v, n in r.items()]
    return [(r, k)]


class KernelNet:
    """A net's unfolding with the simulator's index, sequences and keys (see the module docstring)."""

    def __init__(self, net: Any) -> None:
        # Long by design: one pass over the unfolding that builds every array the kernel reads; its steps share the per-element maps.
        from .randomness import random_source
        from .unfold import NotUnfoldable, unfold
        from .runtime import code_out as _code_out

        if net.is_timed:
            raise NotSimulable(f"net {net.name} is timed")
        if getattr(net, "_flat", None) is None:
            raise NotSimulable(f"net {getattr(net, 'name', net)} has no flat net")
        trip = _NoDraws()
        try:
            with random_source(trip):
                u = unfold(net, max_transitions=MAX_ELEMENTS)
        except NotUnfoldable as e:
            raise NotSimulable(str(e)) from None
        except Exception as e:  # noqa: BLE001 -- an inscription that cannot be unfolded: the Python path runs it
            raise NotSimulable(f"net {net.name}: unfolding raised {type(e).__name__}: {e}") from None
        if trip.drawn:
            raise NotSimulable(f"net {net.name}: an inscription draws random numbers")
        self.net = net
        self.unfolding = u
        labels = u.labels
        nu = len(labels)
        ns = u.num_slots
        ntr = len(net.transitions)
        index = u._slot_index
        place_lo = [int(x) for x in u.place_lo]
        # transitions and groups
        tr_of = np.array([be.transition.index for be in labels], dtype=np.int64)
        tr_lo = np.zeros(ntr, dtype=np.int64)
        tr_n = np.zeros(ntr, dtype=np.int64)
        for i in range(nu - 1, -1, -1):
            tr_lo[tr_of[i]] = i
        for j in tr_of:
            tr_n[j] += 1
        grp_ptr = [0]
        grp_tr: list[int] = []
        tr_group = np.zeros(ntr, dtype=np.int64)
        for g, (_, members) in enumerate(net._groups):
            for j in members:
                grp_tr.append(j)
                tr_group[j] = g
            grp_ptr.append(len(grp_tr))
        # occurrence sequences and enumeration keys
        op_ptr, op_slot, op_delta = [0], [], []
        nkey = np.zeros(ntr, dtype=np.int64)
        keys: list[list[int]] = []
        free_rank = np.zeros(nu, dtype=np.int64)
        per_tr: dict[int, tuple] = {}
        for i, be in enumerate(labels):
            t = be.transition
            j = t.index
            info = per_tr.get(j)
            if info is None:
                info = per_tr[j] = self._transition_info(net, t)
            ins, outs, resets, written, matchers, free_sizes, free_index, code = info
            binding = dict(zip(t.variables, be.values))
            try:
                if code is not None:
                    res = code.fn(*[binding[p] for p in code.inputs])
                    if code.outputs:
                        binding.update(zip(code.outputs, _code_out(res, code.outputs, t.name)))
                for p in sorted(set(ins) | set(outs) | resets):
                    if p not in written:
                        continue
                    lo = place_lo[p]
                    if p not in resets:
                        for k, term in ins.get(p, ()):
                            for v, n in _tokens(term, k, binding):
                                if n:
                                    op_slot.append(lo + index[p][v])
                                    op_delta.append(-n)
                    for k, term in outs.get(p, ()):
                        for v, n in _tokens(term, k, binding):
                            if n:
                                op_slot.append(lo + index[p][v])
                                op_delta.append(n)
            except Exception as e:  # noqa: BLE001
                raise NotSimulable(f"net {net.name}: transition {t.name}: {type(e).__name__}: {e}") from None
            op_ptr.append(len(op_slot))
            nkey[j] = len(matchers)
            keys.append([place_lo[p] + index[p][_value(term, binding)] for p, term in matchers])
            rank = 0
            for v, size, idx in zip(t.variables[len(t.variables) - len(free_sizes):], free_sizes, free_index):
                rank = rank * size + idx[binding[v]]
            free_rank[i] = rank
        kmax = max([len(k) for k in keys], default=0)
        key_slot = np.full((nu, max(kmax, 1)), -1, dtype=np.int64)
        for i, k in enumerate(keys):
            key_slot[i, :len(k)] = k
        # the dependency index: counter -> unfolded binding elements to re-check
        deps: list[list[int]] = [[] for _ in range(ns)]
        for i in range(nu):
            for s in u.pre_slot[u.pre_ptr[i]:u.pre_ptr[i + 1]]:
                deps[int(s)].append(i)
            for a in range(int(u.inh_ptr[i]), int(u.inh_ptr[i + 1])):
                for s in range(int(u.inh_lo[a]), int(u.inh_hi[a])):
                    deps[s].append(i)
        dep_ptr = np.zeros(ns + 1, dtype=np.int64)
        for s in range(ns):
            dep_ptr[s + 1] = dep_ptr[s] + len(deps[s])
        dep_u = np.fromiter((i for d in deps for i in d), dtype=np.int64, count=int(dep_ptr[-1]))

        def arr(x: list) -> np.ndarray:
            return np.asarray(x, dtype=np.int64)

        self.labels = labels
        static = dict(
            tr_of=tr_of, tr_lo=tr_lo, tr_n=tr_n, tr_group=tr_group, grp_ptr=arr(grp_ptr), grp_tr=arr(grp_tr),
            pre_ptr=u.pre_ptr, pre_slot=u.pre_slot, pre_count=u.pre_count, inh_ptr=u.inh_ptr, inh_lo=u.inh_lo,
            inh_hi=u.inh_hi, inh_weight=u.inh_weight, rst_ptr=u.rst_ptr, rst_lo=u.rst_lo, rst_hi=u.rst_hi,
            op_ptr=arr(op_ptr), op_slot=arr(op_slot), op_delta=arr(op_delta), dep_ptr=dep_ptr, dep_u=dep_u,
            nkey=nkey, key_slot=key_slot.ravel(), free_rank=free_rank, slot_place=u.slot_place,
        )
        self.S, self.so = _pack([static[name] for name in _STATIC])
        self.kw = int(key_slot.shape[1])
        self.fast = len(net._groups) == 1
        self.num_elements = nu
        self.num_slots = ns
        self.place_lo = place_lo
        self.slot_value = u.slot_value
        self.snapshot: tuple | None = None  # (initial marking, its KernelState buffer)
        self.plo = np.asarray(place_lo, dtype=np.int64)
        self.memo: dict = {}  # (place, ordered counters, counts) -> MultiSet (immutable: shared)

    @staticmethod
    def _transition_info(net: Any, t: Any) -> tuple:
        """What the kernel needs of a transition, read from its binding plan: its input and
        output terms per place (in the plan's order), the places reset and written, its
        matchers' ``(place, pattern)`` and the sizes and value indexes of its enumerated
        variables (the last of its variables, in loop order)."""
        plan = net._compiled[t.index].plan
        ins = {p: terms for p, terms in plan.inputs}
        outs = {p: tuple((k, term) for k, term, _ in terms) for p, terms in plan.outputs}
        resets = {e.place for e in plan.effects if e.reset}
        matchers = [(m.place, m.pattern) for m in plan.matchers]
        css = [e.colour_set for e in plan.enumerations]
        free_sizes = [cs.size for cs in css]
        free_index = [{v: i for i, v in enumerate(cs.all())} for cs in css]
        return ins, outs, resets, plan.written, matchers, free_sizes, free_index, plan.code


class KernelState:
    """The mutable arrays of one simulation on a :class:`KernelNet` (one int64 buffer),
    and the marking they stand for."""

    def __init__(self, kn: KernelNet, marking: tuple) -> None:
        self.kn = kn
        ns, nu, ntr = kn.num_slots, kn.num_elements, len(kn.net.transitions)
        sizes = dict(counts=ns, stamps=ns, clock=1, enabled=nu, en_list=nu, en_pos=nu, en_cnt=ntr,
                     grp_cnt=len(kn.net._groups) + 1, mark=nu, epoch=1, dirty=len(marking), tmp=nu)
        do = [0]
        for name in _DYNAMIC:
            do.append(do[-1] + sizes[name])
        self.do = np.asarray(do, dtype=np.int64)
        self.D = np.zeros(max(do[-1], 1), dtype=np.int64)
        self._views = {name: self.D[do[i]:do[i + 1]] for i, name in enumerate(_DYNAMIC)}
        self._order: Any = None
        self.load(marking)

    def view(self, name: str) -> np.ndarray:
        return self._views[name]

    def load(self, marking: tuple) -> None:
        """Start from *marking* (the initial marking of the net: from a copy made once)."""
        kn = self.kn
        snap = kn.snapshot
        if snap is not None and snap[0] is marking:
            np.copyto(self.D, snap[1])
            self.marking = marking
            return
        self.D[:] = 0
        counts, stamps = self._views["counts"], self._views["stamps"]
        index = kn.unfolding._slot_index
        clock = 0
        for p, m in enumerate(marking):
            lo = kn.place_lo[p]
            ix = index[p]
            for v, n in m.items():
                j = ix.get(v)
                if j is None:
                    raise NotSimulable(f"token {v!r} on place {kn.net.places[p].name} is outside its colour set")
                counts[lo + j] = n
                stamps[lo + j] = clock
                clock += 1
        self._views["clock"][0] = clock
        _k().init_packed(kn.S, kn.so, kn.kw, self.D, self.do)
        self.marking = marking
        if snap is None and marking is kn.net.initial_state.marking:
            kn.snapshot = (marking, self.D.copy())

    def sync(self) -> tuple:
        """The marking of the counters: the places changed since the last call rebuilt
        (their tokens in the order of their insertion stamps, i.e. the dict order the
        Python backend gives them; a multiset seen before is reused), the others the
        same objects."""
        kn = self.kn
        if self._order is None:
            ns, np_ = kn.num_slots, len(self.marking)
            self._order = (np.zeros(max(ns, 1), dtype=np.int64), np.zeros(max(ns, 1), dtype=np.int64),
                           np.zeros(np_ + 1, dtype=np.int64), np.zeros(max(np_, 1), dtype=np.int64))
        oslot, ocnt, optr, places = self._order
        k = _k().order_dirty(self.D, self.do, kn.plo, oslot, ocnt, optr, places)
        if not k:
            return self.marking
        m = list(self.marking)
        values = kn.slot_value
        memo = kn.memo
        make = MultiSet._make
        ptr = optr[:k + 1].tolist()
        for i, p in enumerate(places[:k].tolist()):
            a, b = ptr[i], ptr[i + 1]
            key = (p, oslot[a:b].tobytes(), ocnt[a:b].tobytes())
            x = memo.get(key)
            if x is None:
                if len(memo) >= _MEMO_LIMIT:
                    memo.clear()
                x = memo[key] = make({values[s]: c for s, c in zip(oslot[a:b].tolist(), ocnt[a:b].tolist())})
            m[p] = x
        self.marking = tuple(m)
        return self.marking


def _pack(arrays: list) -> tuple[np.ndarray, np.ndarray]:
    so = [0]
    for a in arrays:
        so.append(so[-1] + len(a))
    buf = np.zeros(max(so[-1], 1), dtype=np.int64)
    for a, lo in zip(arrays, so):
        buf[lo:lo + len(a)] = a
    return buf, np.asarray(so, dtype=np.int64)


_KERNELS: Any = None


def _k() -> Any:
    global _KERNELS
    if _KERNELS is None:
        from . import _sim_jit

        _KERNELS = _sim_jit
    return _KERNELS


def available() -> bool:
    """Whether numba can be imported (the kernel's condition)."""
    try:
        _k()
    except Exception:  # noqa: BLE001 -- no numba or a broken one: the Python path
        return False
    return True


def rng_arrays(rng: random.Random) -> tuple[np.ndarray, np.ndarray, tuple]:
    """The MT19937 state of *rng* as the kernel's arrays ``(mt, pos)``, and what else it holds."""
    version, internal, gauss = rng.getstate()
    return (np.array(internal[:624], dtype=np.int64), np.array([internal[624]], dtype=np.int64),
            (version, gauss))


def set_rng(rng: random.Random, mt: np.ndarray, pos: np.ndarray, rest: tuple) -> None:
    """Give *rng* the kernel's MT19937 state (the stream goes on where the kernel stopped)."""
    version, gauss = rest
    rng.setstate((version, tuple(mt.tolist()) + (int(pos[0]),), gauss))


def run(ks: KernelState, mt: np.ndarray, pos: np.ndarray, steps: int, by_transition: bool,
        stop_tr: np.ndarray, trace: np.ndarray) -> tuple[int, int]:
    """Run up to *steps* steps (at most ``len(trace)``), stopping after a step of a
    transition with ``stop_tr[j]``, drawing from the MT19937 state *mt*, *pos*.
    Returns ``(done, status)``; status 0: steps done, 1: dead, 2: stopped after a
    marked transition.  ``trace[:done]`` are the unfolded binding elements that occurred."""
    kn = ks.kn
    return _k().run_packed(kn.S, kn.so, kn.kw, ks.D, ks.do, mt, pos, steps, by_transition,
                           kn.fast and not by_transition, stop_tr, trace)
