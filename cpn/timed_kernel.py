"""The simulator's machine-code kernel for timed nets (numba), on a lazy unfolding.

:class:`TimedKernelState` holds one simulation's arrays over a
:class:`~cpn.timed_unfold.TimedKernelNet`: per slot its count, its insertion
stamp (the token's place in its place's dict, as in :mod:`cpn.sim_kernel`) and
its sorted timestamps; per element whether it is enabled and when it is ready.
The kernel (:mod:`cpn._tsim_jit`) re-checks after a step only the elements that
demand a changed slot.  It makes the choices of the Python path's timed loop
for the same random numbers -- the earliest ready time, the best priority, the
ready bindings counted in transition order, then the *k*-th in enumeration
order -- on CPython's MT19937, so a seed gives the same run on both.
:meth:`cpn.simulator.Simulator` runs on it (the log, monitors, breakpoints,
``until``, the steps left to Python and the growth of the unfolding).

Times are ints in the kernel: a state with a time that is not an int (a float
delay, ``until`` at a fraction) runs on the Python path.

>>> from models.classic import timed_protocol
>>> from cpn.simulator import Simulator
>>> tp = timed_protocol.net()
>>> a, b = Simulator(tp, seed=3, backend="compiled"), Simulator(tp, seed=3, backend="python")
>>> a.run(until=5000).state == b.run(until=5000).state, a.engine
(True, 'compiled')
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .multiset import MultiSet, TimedMultiSet
from .sim_kernel import NotSimulable
from .timed_unfold import MAX_TIME, TimedKernelNet, _is_int, timed_kernel_net

__all__ = ["TimedKernelState", "TimedKernelNet", "timed_kernel_net", "NotSimulable"]

_CAP = 8  # timestamps per slot a kernel state starts with (grown when a place fills up)
MAX_TIMESTAMPS = 1 << 25  # slots x capacity (256 MB): beyond, the state runs on the Python path


class TimedKernelState:
    """The kernel's mutable arrays for one simulation, and the state they stand for."""

    def __init__(self, kn: TimedKernelNet) -> None:
        self.kn = kn
        self.version = -1
        self.marking: tuple | None = None
        self.cap = _CAP
        self.trace: tuple | None = None  # the steps of the last run: element, combination, time
        self.out = np.zeros(3, dtype=np.int64)  # the step left to Python

    def load(self, marking: tuple, now: Any) -> None:
        """Start from *marking* at model time *now* (growing the unfolding for its values).
        Raises :class:`~cpn.sim_kernel.NotSimulable` for a time that is not an int."""
        from . import _tsim_jit

        kn = self.kn
        if kn.failed is not None:
            raise NotSimulable(kn.failed)
        if not _is_int(now) or not -MAX_TIME <= now <= MAX_TIME:
            raise NotSimulable(f"model time {now!r} is not an int of at most {MAX_TIME}")
        occupied = []
        top = 0
        for p, m in enumerate(marking):
            timed = kn.timed[p]
            for v, n in m._d.items():
                occupied.append((p, kn.slot(p, v)))
                if timed:
                    if not all(_is_int(x) and -MAX_TIME <= x <= MAX_TIME for x in n):
                        raise NotSimulable(f"a token of place {kn.net.places[p].name} has a time that is not "
                                           f"an int of at most {MAX_TIME}")
                    top = max(top, len(n))
        kn.explore(occupied, kn.steps)
        while self.cap < top:
            self.cap *= 2
        S, so, kw, labels, ne, ns, ntr = kn.arrays()
        if ns * self.cap > MAX_TIMESTAMPS:  # (one capacity for every slot)
            raise NotSimulable(f"{top} tokens of one value on a place: more timestamps than the kernel keeps")
        from ._tsim_jit import DYNAMIC, SCALARS

        sizes = dict(counts=ns, stamps=ns, enabled=ne, en_list=ne, en_pos=ne, en_cnt=ntr, rt=ne, mark=ne,
                     dirty=len(marking), tmp=ne, tmin=ntr, rj=ntr, rc=ntr, scal=SCALARS)
        do = [0]
        for name in DYNAMIC:
            do.append(do[-1] + sizes[name])
        self.do = np.asarray(do, dtype=np.int64)
        self.D = D = np.zeros(max(do[-1], 1), dtype=np.int64)
        self.ts = ts = np.zeros(max(ns, 1) * self.cap, dtype=np.int64)
        counts, stamps = D[do[0]:do[1]], D[do[1]:do[2]]
        clock = 0
        cap = self.cap
        for p, m in enumerate(marking):
            sid, ix = kn.sid[p], kn.ix[p]
            timed = kn.timed[p]
            for v, n in m._d.items():
                s = sid[ix[v]]
                if timed:
                    counts[s] = len(n)
                    ts[s * cap:s * cap + len(n)] = n
                else:
                    counts[s] = n
                stamps[s] = clock
                clock += 1
        scal = D[do[13]:do[14]]
        scal[0] = clock
        scal[2] = now
        _tsim_jit.init(S, so, D, self.do, ts, cap)
        self.S, self.so, self.kw, self.labels = S, so, kw, labels
        self.version = kn.version
        self.marking = marking
        self.now = now
        self._order = (np.zeros(max(ns, 1), dtype=np.int64), np.zeros(len(marking) + 1, dtype=np.int64),
                       np.zeros(max(len(marking), 1), dtype=np.int64))

    def run(self, mt: np.ndarray, pos: np.ndarray, steps: int, by_transition: bool, ngroups: int,
            until: Any, stop_tr: np.ndarray) -> tuple[int, int]:
        """Up to *steps* steps (at most ``_CHUNK``-sized buffers grow to fit) from the MT19937
        state *mt*, *pos*; returns ``(done, status)`` (:func:`cpn._tsim_jit.run`).  The
        steps are ``trace[:done]`` (element, combination, time); a step left to Python is
        ``out`` (element, combination, time)."""
        from ._tsim_jit import run

        if self.trace is None or len(self.trace[0]) < steps:
            self.trace = tuple(np.zeros(steps, dtype=np.int64) for _ in range(3))
        te, tc, tt = self.trace
        done, status = run(self.S, self.so, self.kw, self.D, self.do, self.ts, self.cap, mt, pos, steps,
                           by_transition, ngroups, until is not None, _until(until), stop_tr, te, tc, tt, self.out)
        self.kn.steps += done
        return done, status

    def sync(self) -> tuple:
        """The marking of the arrays: the places changed since the last call rebuilt
        (values in the order of their stamps: the Python path's dict order), the
        others the same objects."""
        from ._tsim_jit import order_dirty

        oslot, optr, places = self._order
        k = order_dirty(self.S, self.so, self.D, self.do, oslot, optr, places)
        self.now = int(self.D[self.do[13] + 2])
        if not k:
            return self.marking
        kn = self.kn
        counts = self.D[self.do[0]:self.do[1]]
        cap = self.cap
        ts = self.ts
        values = kn.slot_value
        m = list(self.marking)
        ptr = optr[:k + 1].tolist()
        for i, p in enumerate(places[:k].tolist()):
            slots = oslot[ptr[i]:ptr[i + 1]].tolist()
            if kn.timed[p]:
                m[p] = TimedMultiSet._make({values[s]: tuple(ts[s * cap:s * cap + int(counts[s])].tolist())
                                            for s in slots})
            else:
                m[p] = MultiSet._make({values[s]: int(counts[s]) for s in slots})
        self.marking = tuple(m)
        return self.marking


def _until(until: Any) -> Any:
    """*until* for the kernel: an int as an int64 (kernel times stay below
    :data:`~cpn.timed_unfold.MAX_TIME`, so a larger one is as good as 2**62), else a float."""
    if until is None:
        return 0
    if isinstance(until, int):
        return min(until, 1 << 62)
    return float(until)
