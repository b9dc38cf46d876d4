"""The simulator: a small kernel over a compiled :class:`cpn.Net`.

A :class:`Simulator` holds the current :class:`cpn.State`, a seeded random
source, a step counter, an optional simulation log and the monitors attached
to it.  It is used two ways:

* **automatically** -- :meth:`Simulator.run` fires randomly chosen enabled
  binding elements until a number of steps, a model time, a breakpoint
  monitor or a dead marking;
* **step by step** -- :meth:`Simulator.enabled` lists the binding elements
  that may occur next, :meth:`Simulator.fire` fires a chosen one,
  :meth:`Simulator.step` fires a random one and :meth:`Simulator.advance_time`
  moves the clock to the next enabling time.

**Random choice.**  By default (``policy="binding"``) every step picks
*uniformly among the enabled binding elements* (those of
:meth:`cpn.Net.enabled`: earliest enabling time, highest priority).  CPN Tools
instead picks an enabled transition instance first and then one of its
bindings; ``policy="transition"`` does that (uniform over transition
instances, then uniform over that instance's bindings).  The two differ when
transitions have different numbers of bindings -- notably when randomness is
modelled by free variables (see below), where ``"transition"`` keeps a
transition with a 10-valued random variable from being chosen 10 times as
often as its neighbours.

**Randomness in models.**  Inscriptions are pure functions of their
variables, so CPN ML's ``discrete(1,10)`` or ``ran()`` is modelled by a
*free variable* over a small finite colour set (bound by no input arc): the
engine enumerates each value as its own binding element, the state space
explores every outcome, and the simulator draws one uniformly.  A weighted
draw is a free variable over a colour set whose values are mapped by the
inscription (e.g. ``r`` over 1..10 with success when ``r <= 9``: 90 %).

**Reproducibility.**  The random source is a :class:`random.Random` seeded
from a :class:`numpy.random.SeedSequence`; no global random state is used.
The same seed (and the same net and monitors) gives the same run;
:attr:`Simulator.seed` records the entropy used when none was given.

**Backends.**  Three engines make the same choices -- the same seed gives the
same run, step for step, and leaves the random stream in the same place:

* ``"python"`` keeps, per transition instance, its enabled bindings in the
  current marking and after a step re-enumerates only the transition
  instances that read a place the step wrote (the dependency index of
  :mod:`cpn.sim_index`, built once per net).  A free variable that neither the
  guard nor an input arc uses (a random draw modelled as a free variable) is
  counted, not listed: its values multiply the bindings of the input arcs.
  Timed: each transition instance keeps its earliest ready time, so the clock
  advances to the minimum over the enabled instances, not over every token.
* ``"compiled"`` runs an untimed net with finite colour sets on its unfolding
  in machine code (:mod:`cpn.sim_kernel`): per-counter dependencies, and the
  tokens' dict order kept as insertion stamps, so that the *r*-th enabled
  binding element is the Python path's *r*-th; CPython's MT19937 runs on the
  state of the simulator's :class:`random.Random`.  A timed net runs on an
  unfolding made as the run meets new token values (:mod:`cpn.timed_kernel`),
  with per-slot sorted timestamps and ready times; a state whose times are not
  ints runs on the Python path, and so does the rest of a run whose values keep
  growing (tokens that record a time or a serial number).  A net it cannot run
  is refused (infinite colour sets when untimed, inhibitor or reset arcs or
  inscriptions that read ``now`` when timed, inscriptions that draw random
  numbers).
* ``"reference"`` is the simulator as it was before them, kept for tests and
  benchmarks.

``"auto"`` (the default) takes the Python path, and switches to the compiled
one after :data:`AUTO_STEPS` steps (a timed net: :data:`AUTO_STEPS_TIMED`)
when the net can run there (at once when the net's kernel was built before):
short runs do not pay for unfolding the net and loading numba.  While the kernel holds the random stream, a monitor
that draws from :func:`current_random` does not change the run (on the other
backends it would).

**Monitors** (:mod:`cpn.monitors`) are observers: after each step the
simulator calls those attached to the occurring transition instance, with
the binding element and the new (immutable) state.  They cannot change the
run; a breakpoint monitor only asks it to stop.

>>> import cpn
>>> PH = cpn.colours.index("PH", 1, 3)
>>> p = cpn.var("p", PH)
>>> top = cpn.Module("Ring")
>>> a = top.place("A", PH, init=PH.all())
>>> move = top.transition("Move")
>>> _ = top.arc(a, move, p); _ = top.arc(move, a, lambda p: PH.succ(p))
>>> sim = Simulator(cpn.Net(top), seed=1, log=True)
>>> sim.enabled()
[(Ring'Move 1, <p=ph(1)>), (Ring'Move 1, <p=ph(2)>), (Ring'Move 1, <p=ph(3)>)]
>>> r = sim.run(steps=5)
>>> r.steps, r.reason
(5, 'steps')
>>> Simulator(cpn.Net(top), seed=1, log=True).run(steps=5).state == r.state
True
>>> len(sim.log)
5
"""

# Long by design: the Simulator keeps its interchangeable loops (the reference, the Python path on the dependency index, the hand-over to the kernel) side by side, so that their equal choices can be read against each other.

from __future__ import annotations

from bisect import insort as _insort
import numbers
import random
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from .randomness import current_random, random_source
from .errors import CPNError, NotEnabledError
from .net import Net
from .sim_index import dependency_index
from .state import BindingElement, State

__all__ = ["Simulator", "RunResult", "LogEntry", "SimulationError", "make_random", "current_random", "random_source"]

_POLICIES = ("binding", "transition")
_BACKENDS = ("auto", "compiled", "python", "reference")
#: ``backend="auto"``: steps a simulator makes on the Python path before it builds the kernel
AUTO_STEPS = 5000
#: the same for a timed net: its kernel unfolds it as the run goes, and gives the unfolding
#: up when the tokens' values keep growing; a run this long pays that attempt back
AUTO_STEPS_TIMED = 20000
_CHUNK = 1 << 16  # steps per kernel call (Ctrl-C is seen between calls)


def _sim_kernel() -> Any:
    from . import sim_kernel

    return sim_kernel


def _sim_kernel_cached(net: Any) -> bool:
    """Whether the kernel of *net* was built already (then "auto" uses it at once)."""
    import sys

    mod = sys.modules.get("cpn.timed_unfold" if net.is_timed else "cpn.sim_kernel")
    if mod is None:
        return False
    try:
        got = mod._CACHE.get(net)
    except TypeError:
        return False
    return got is not None and not isinstance(got, Exception)


class SimulationError(CPNError, RuntimeError):
    """A simulator used in a way it cannot honour (e.g. stepping after finish)."""


class LogEntry(NamedTuple):
    """One step of a simulation log: step number (from 1), model time, binding element."""

    step: int
    time: Any
    binding_element: BindingElement


@dataclass(frozen=True)
class RunResult:
    """The outcome of :meth:`Simulator.run`.

    ``reason`` is one of ``"steps"`` (the step limit was reached),
    ``"until"`` (the next step would occur after the time limit), ``"dead"``
    (a dead marking), ``"breakpoint"`` (``breakpoint`` names the monitor) or
    ``"interrupted"`` (Ctrl-C; the result is *partial*).
    """

    steps: int
    total_steps: int
    time: Any
    state: State
    reason: str
    breakpoint: str | None = None

    @property
    def interrupted(self) -> bool:
        return self.reason == "interrupted"

    def __str__(self) -> str:
        why = {"steps": "step limit reached", "until": "time limit reached", "dead": "dead marking",
               "breakpoint": f"breakpoint {self.breakpoint}", "interrupted": "INTERRUPTED (partial result)"}
        return f"{self.steps} steps (total {self.total_steps}), model time {self.time}: {why.get(self.reason, self.reason)}"


def make_random(seed: int | np.random.SeedSequence | None) -> tuple[random.Random, int | None]:
    """A :class:`random.Random` seeded from *seed* (an int, a SeedSequence or
    ``None`` for fresh entropy), and the entropy used (to reproduce the run).

    >>> r1, e1 = make_random(42); r2, _ = make_random(42)
    >>> r1.random() == r2.random(), e1
    (True, 42)
    """
    if isinstance(seed, np.random.SeedSequence):
        ss = seed
    elif seed is None:
        ss = np.random.SeedSequence()
    elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
        if seed < 0:
            raise SimulationError(f"seed must be a non-negative int, got {int(seed)!r}")
        ss = np.random.SeedSequence(int(seed))
    else:
        raise SimulationError(f"seed must be an int, a numpy SeedSequence or None, got {seed!r} ({type(seed).__name__})")
    words = ss.generate_state(4, np.uint64)
    value = 0
    for w in words:
        value = (value << 64) | int(w)
    entropy = ss.entropy if isinstance(ss.entropy, int) and not ss.spawn_key else None
    return random.Random(value), entropy



def _notify(monitors: Any, net: Any, be: BindingElement, state: State) -> str | None:
    """Let every monitor of the fired transition observe the step (all of them, in order);
    the name of the first breakpoint that fired, or None."""
    hit = None
    for mon in monitors:
        if mon.step(net, be, state) and hit is None:
            hit = mon.name
    return hit

class Simulator:
    """Simulate a net: random automatic runs or step-by-step use.

    Parameters
    ----------
    net:
        The compiled net.
    seed:
        An int, a :class:`numpy.random.SeedSequence` (e.g. from
        ``SeedSequence.spawn`` for replications) or ``None`` (fresh entropy,
        recorded in :attr:`seed`).
    monitors:
        Monitors (:mod:`cpn.monitors`) to attach.
    log:
        Keep a simulation log (:attr:`log`, a list of :class:`LogEntry`).
    policy:
        ``"binding"`` (uniform over enabled binding elements, the default) or
        ``"transition"`` (CPN Tools: uniform over enabled transition
        instances, then over their bindings).
    state:
        Start from this state instead of the initial state.
    backend:
        ``"auto"`` (the default), ``"compiled"``, ``"python"`` or
        ``"reference"``; see *Backends* in the module docstring.  All four
        make the same choices: the same seed gives the same run.
    """

    def __init__(
        self,
        net: Net,
        seed: int | np.random.SeedSequence | None = None,
        monitors: Iterable[Any] = (),
        log: bool = False,
        policy: str = "binding",
        state: State | None = None,
        backend: str = "auto",
    ) -> None:
        if policy not in _POLICIES:
            raise SimulationError(f"policy must be one of {_POLICIES}, got {policy!r}")
        if backend not in _BACKENDS:
            raise SimulationError(f"backend must be one of {_BACKENDS}, got {backend!r}")
        self.backend = backend
        self.net = net
        self.policy = policy
        self._rng, self.seed = make_random(seed)
        self.state: State = net.initial_state if state is None else state
        self.steps = 0
        self.log: list[LogEntry] | None = [] if log else None
        self.monitors: list[Any] = []
        self._triggers: list[tuple] = [() for _ in net.transitions]
        self._started = False
        self._finished = False
        self._done = 0
        self._last: BindingElement | None = None
        self._cache: list[list] = []
        self._cache_marking: tuple | None = None
        self._affected_cache: list[tuple[int, ...]] | None = None
        self._index = dependency_index(net) if backend != "reference" else None
        self._pcache: tuple = ()
        self._pcache_marking: tuple | None = None
        self._switch_at = -1
        self._auto_steps = AUTO_STEPS_TIMED if net.is_timed else AUTO_STEPS
        self._offset = 0
        self._py_steps = 0
        self._kernel: Any = None
        self._kernel_failed: str | None = None
        self._kstate: Any = None
        self._stop_tr: Any = None
        self._trace: Any = None
        self._mt: Any = None  # the random state while the kernel holds it (see _rng_to_python)
        self.attach(*monitors)

    # -- monitors ---------------------------------------------------------
    def attach(self, *monitors: Any) -> None:
        """Attach monitors; each is told which transition instances trigger it."""
        if self._started:
            raise SimulationError("attach monitors before the first step")
        names = {m.name for m in self.monitors}
        for m in monitors:
            if m.name in names:
                raise SimulationError(f"two monitors are named {m.name!r}; monitor names must be unique")
            names.add(m.name)
            triggers = m.bind(self.net)
            self.monitors.append(m)
            idx = range(len(self.net.transitions)) if triggers is None else triggers
            for i in idx:
                self._triggers[i] = self._triggers[i] + (m,)

    def monitor(self, name: str) -> Any:
        """An attached monitor by name."""
        for m in self.monitors:
            if m.name == name:
                return m
        raise KeyError(f"no monitor named {name!r}; monitors: {[m.name for m in self.monitors]}")

    def start(self) -> None:
        """Begin the simulation: call each monitor's ``start`` (done by the first step)."""
        if self._finished:
            raise SimulationError("this simulation has finished; make a new Simulator to run again")
        if not self._started:
            self._started = True
            for m in self.monitors:
                m.start(self.net, self.state)

    def finish(self) -> None:
        """End the simulation: call each monitor's ``finish`` (once)."""
        self.start()
        if not self._finished:
            self._finished = True
            for m in self.monitors:
                m.finish(self.net, self.state)

    @property
    def finished(self) -> bool:
        return self._finished

    # -- step by step ---------------------------------------------------------
    @property
    def time(self) -> Any:
        """The current model time."""
        return self.state.time

    def enabled(self) -> list[BindingElement]:
        """The binding elements that may occur next (see :meth:`cpn.Net.enabled`)."""
        return self.net.enabled(self.state)

    def enabling_time(self) -> Any:
        """The model time of the next step, or ``None`` in a dead marking."""
        return self.net.enabling_time(self.state)

    def advance_time(self, to: Any = None) -> Any:
        """Move the clock without firing: to the next enabling time, or to *to*
        (which may not pass the next enabling time).  Returns the new time."""
        t = self.net.enabling_time(self.state)
        if to is None:
            if t is None:
                raise SimulationError(f"dead marking at model time {self.state.time}: no enabling time to advance to")
            to = t
        if to < self.state.time:
            raise SimulationError(f"cannot move the clock back from {self.state.time} to {to}")
        if t is not None and to > t:
            raise SimulationError(f"cannot advance to {to}: a binding element is enabled at {t}")
        if to != self.state.time:
            self.state = self.state.replace(time=to)
        return to

    def fire(self, be: BindingElement) -> State:
        """Fire the chosen binding element (checked: it must be enabled)."""
        self.start()
        self._check_open()
        if be.transition is not self.net.transitions[be.transition.index]:
            raise NotEnabledError(f"binding element {be!r} belongs to another net")
        self._rng_to_python()
        with random_source(self._rng):
            self.state = state = self.net.fire(self.state, be)
        self.steps += 1
        if self.log is not None:
            self.log.append(LogEntry(self.steps, state.time, be))
        for m in self._triggers[be.transition.index]:
            m.step(self.net, be, state)
        return state

    def step(self) -> BindingElement | None:
        """Fire one randomly chosen enabled binding element; ``None`` if dead."""
        r = self.run(steps=1, finish=False)
        return self._last if r.steps else None

    def _check_open(self) -> None:
        if self._finished:
            raise SimulationError("this simulation has finished; make a new Simulator to run again")

    # -- automatic -----------------------------------------------------------
    def run(self, steps: int | None = None, until: Any = None, finish: bool = True) -> RunResult:
        """Fire random binding elements until *steps* steps, model time
        *until*, a breakpoint monitor or a dead marking (whichever first).

        With ``until``, a step whose enabling time is after *until* does not
        occur; the clock is then moved to *until* (nothing happens in
        between).  ``finish=False`` keeps the simulation open (monitors are
        not finished) so that ``run`` can be called again, e.g. in chunks.
        Ctrl-C ends the run with ``reason="interrupted"``.
        """
        if steps is not None and (not isinstance(steps, int) or isinstance(steps, bool) or steps < 0):
            raise SimulationError(f"steps must be a non-negative int, got {steps!r}")
        if until is not None:
            if isinstance(until, bool) or not isinstance(until, numbers.Real) or until != until:
                raise SimulationError(f"until must be a model time (a number, not NaN), got {until!r}")
            if steps is None and not self.net.is_timed:
                raise SimulationError(
                    f"net {self.net.name} is untimed: its model time stays 0, so until={until!r} alone would "
                    f"never end the run; give steps= (a step limit) as well"
                )
        self.start()
        self._check_open()
        try:
            with random_source(self._rng):
                done, reason, bp = self._dispatch(steps, until)
        except KeyboardInterrupt:
            done, reason, bp = self._done, "interrupted", None
        if finish:
            self.finish()
        return RunResult(done, self.steps, self.state.time, self.state, reason, bp)

    def _dispatch(self, steps: int | None, until: Any) -> tuple[int, str, str | None]:
        backend = self.backend
        self._offset = 0
        if backend != "compiled" and self._kernel is None:
            self._rng_to_python()
        if backend == "reference":
            return self._loop_reference(steps, until)
        if backend == "python":
            return self._loop_python(steps, until)
        if self._kernel is None and not self._kernel_failed:
            if backend == "compiled" or self._py_steps >= self._auto_steps or _sim_kernel_cached(self.net):
                self._load_kernel()
        if self._kernel is not None:
            return self._loop_compiled(steps, until)
        eligible = not self._kernel_failed
        self._switch_at = self._auto_steps - self._py_steps if eligible else -1
        try:
            done, reason, bp = self._loop_python(steps, until)
        finally:
            self._switch_at = -1
        self._py_steps += done
        if reason != "switch":
            return done, reason, bp
        self._load_kernel()
        self._offset = done
        rest = None if steps is None else steps - done
        if self._kernel is not None:
            more, reason, bp = self._loop_compiled(rest, until)
        else:
            more, reason, bp = self._loop_python(rest, until)
        return done + more, reason, bp

    def _rng_to_python(self) -> None:
        """Hand the random stream back from the kernel to :attr:`_rng` (before Python draws)."""
        if self._mt is not None:
            from . import sim_kernel

            sim_kernel.set_rng(self._rng, *self._mt)
            self._mt = None

    def _load_kernel(self) -> None:
        """The net's kernel (:mod:`cpn.sim_kernel`), or a note why there is none."""
        from . import sim_kernel

        try:
            if not sim_kernel.available():
                raise sim_kernel.NotSimulable("numba cannot be imported")
            if self.net.is_timed:
                from .timed_kernel import timed_kernel_net

                self._kernel = timed_kernel_net(self.net)
            else:
                self._kernel = sim_kernel.kernel_net(self.net)
        except sim_kernel.NotSimulable as e:
            self._kernel_failed = str(e)
            if self.backend == "compiled":
                raise SimulationError(f"backend='compiled' cannot simulate net {self.net.name}: {e}") from None

    @property
    def engine(self) -> str:
        """Which path runs the steps: ``"compiled"``, ``"python"`` or ``"reference"``
        (``"python"`` for a timed net whose kernel gave its unfolding up, whatever the
        backend)."""
        if self.backend == "reference":
            return "reference"
        if self.backend == "compiled" and not self._kernel_failed:
            return "compiled"
        return "compiled" if self._kernel is not None and self.backend != "python" else "python"

    # -- the compiled path ----------------------------------------------------
    def _loop_compiled(self, steps: int | None, until: Any) -> tuple[int, str, str | None]:
        if self.net.is_timed:
            return self._loop_timed(steps, until)
        sim_kernel = _sim_kernel()
        net = self.net
        state = self.state
        if until is not None and state.time > until:
            return 0, "until", None
        ks = self._kstate
        if ks is None:
            ks = self._kstate = sim_kernel.KernelState(self._kernel, state.marking)
        elif ks.marking is not state.marking:
            ks.load(state.marking)
        labels = self._kernel.labels
        triggers = self._triggers
        stop_tr = self._stop_tr
        if stop_tr is None:
            stop_tr = self._stop_tr = np.array([1 if m else 0 for m in triggers], dtype=np.uint8)
        by_transition = self.policy == "transition"
        log = self.log
        first = self.steps
        offset = self._offset
        chunk = _CHUNK if steps is None else max(1, min(_CHUNK, steps))
        trace = self._trace
        if trace is None or len(trace) < chunk:
            trace = self._trace = np.zeros(chunk, dtype=np.int64)
        done = 0
        reason, bp = "steps", None
        be = None
        if self._mt is None:
            self._mt = sim_kernel.rng_arrays(self._rng)
        mt, pos, _ = self._mt
        kn = self._kernel
        run_packed = sim_kernel._k().run_packed
        S, so, kw, D, do = kn.S, kn.so, kn.kw, ks.D, ks.do
        fast = kn.fast and not by_transition
        try:
            while steps is None or done < steps:
                n = chunk if steps is None else min(chunk, steps - done)
                d, status = run_packed(S, so, kw, D, do, mt, pos, n, by_transition, fast, stop_tr, trace)
                if d:
                    be = labels[trace[d - 1]]
                    if log is not None:
                        base = first + done + 1
                        log.extend([LogEntry(base + i, 0, labels[u]) for i, u in enumerate(trace[:d].tolist())])
                    done += d
                    self._done = offset + done
                    self.steps = first + done
                if status == 1:
                    reason = "dead"
                    break
                if status == 2:
                    state = State(ks.sync(), 0)
                    self.state = state
                    hit = _notify(triggers[be.transition.index], net, be, state)
                    if hit is not None:
                        reason, bp = "breakpoint", hit
                        break
        finally:
            m = ks.sync()
            if m is not self.state.marking:
                self.state = State(m, 0)
            self.steps = first + done
            self._done = offset + done
            if be is not None:
                self._last = be
        return done, reason, bp

    def _loop_timed(self, steps: int | None, until: Any) -> tuple[int, str, str | None]:
        """A timed net on :mod:`cpn.timed_kernel`; a state it cannot load (a time that is
        not an int) runs on the Python path, and so does the rest of a run whose
        unfolding outgrows the kernel."""
        try:
            done, reason, bp = self._loop_timed_kernel(steps, until)
        except _sim_kernel().NotSimulable as e:  # nothing done yet
            if self._kernel.failed is not None:
                self._kernel, self._kernel_failed = None, str(e)
            done, reason, bp = 0, "switch", None
        if reason != "switch":
            return done, reason, bp
        self._rng_to_python()
        self._offset += done
        more, reason, bp = self._loop_python(None if steps is None else steps - done, until)
        return done + more, reason, bp

    def _loop_timed_kernel(self, steps: int | None, until: Any) -> tuple[int, str, str | None]:
        """The run on the kernel of a timed net (``_kernel``, a :class:`cpn.timed_unfold.TimedKernelNet`):
        the same steps, log, monitors and stop reasons as the Python path.  Raises
        :class:`~cpn.sim_kernel.NotSimulable` before any step when the state cannot be
        loaded (a time that is not an int)."""
        # Long by design: the hand-over loop: kernel calls, then per status the log, the monitors, the steps left to Python and the growth of the unfolding.
        from .timed_kernel import NotSimulable, TimedKernelState

        sim_kernel = _sim_kernel()

        net = self.net
        state = self.state
        if until is not None and state.time > until:
            return 0, "until", None
        kn = self._kernel
        ks = self._kstate
        if ks is None or not isinstance(ks, TimedKernelState):
            ks = self._kstate = TimedKernelState(kn)
        if ks.version != kn.version or ks.marking is not state.marking or ks.now != state.time:
            ks.load(state.marking, state.time)
        trs = net.transitions
        combos = [pl.combos for pl in self._index.plans]
        triggers = self._triggers
        stop_tr = self._stop_tr
        if stop_tr is None:
            stop_tr = self._stop_tr = np.array([1 if m else 0 for m in triggers], dtype=np.int64)
        by_transition = self.policy == "transition"
        ngroups = len(self._index.groups)
        log = self.log
        first = self.steps
        offset = self._offset
        chunk = _CHUNK if steps is None else max(1, min(_CHUNK, steps))
        if self._mt is None:
            self._mt = sim_kernel.rng_arrays(self._rng)
        mt, pos, _ = self._mt
        BE = BindingElement
        done = 0
        reason, bp = "steps", None
        last: tuple | None = None

        def element(e: int, c: int, labels: list | None = None) -> BindingElement:
            j, prefix = (ks.labels if labels is None else labels)[e]
            return BE(trs[j], prefix + combos[j][c])

        live = True  # the arrays hold the simulator's state (False while a step left to Python is loaded)
        try:
            while steps is None or done < steps:
                n = chunk if steps is None else min(chunk, steps - done)
                d, status = ks.run(mt, pos, n, by_transition, ngroups, until, stop_tr)
                te, tc, tt = ks.trace
                if d:
                    last = (int(te[d - 1]), int(tc[d - 1]), ks.labels)
                    if log is not None:
                        base = first + done + 1
                        log.extend([LogEntry(base + i, t, element(e, c)) for i, (e, c, t) in
                                    enumerate(zip(te[:d].tolist(), tc[:d].tolist(), tt[:d].tolist()))])
                    done += d
                    self._done = offset + done
                    self.steps = first + done
                if status == 1:
                    reason = "dead"
                    break
                if status == 3:
                    reason = "until"
                    break
                if status == 2:
                    be = element(*last)
                    state = self.state = State(ks.sync(), ks.now)
                    hit = _notify(triggers[be.transition.index], net, be, state)
                    if hit is not None:
                        reason, bp = "breakpoint", hit
                        break
                    continue
                if status == 0:
                    continue
                if status == 4:  # the step is Python's: apply raises what it raises there
                    e, c, t = (int(x) for x in ks.out)
                    be = element(e, c)
                    m = net._compiled[be.transition.index].apply(ks.sync(), be.values, t)
                    live = False
                    last = (e, c, ks.labels)
                    done += 1
                    self._done = offset + done
                    self.steps = first + done
                    state = self.state = State(m, t)
                    if log is not None:
                        log.append(LogEntry(self.steps, t, be))
                    mons = triggers[be.transition.index]
                    if mons:
                        hit = _notify(mons, net, be, state)
                        if hit is not None:
                            reason, bp = "breakpoint", hit
                            break
                else:  # 5: a token reached a slot not explored yet: the unfolding grows
                    m, t = ks.sync(), ks.now
                    ks.version = -1  # (reloaded, so explored, before the kernel runs again)
                    be = element(*last)
                    mons = triggers[be.transition.index]
                    if mons:
                        hit = _notify(mons, net, be, State(m, t))
                        if hit is not None:
                            reason, bp = "breakpoint", hit
                            break
                try:
                    ks.load(m, t)
                except NotSimulable as err:  # the rest of the run on the Python path
                    live = False
                    self.state = State(m, t)
                    if kn.failed is not None:  # for good (else: this state only, e.g. float times)
                        self._kernel, self._kernel_failed = None, str(err)
                    reason = "switch"
                    break
                live = True
        finally:
            if live and ks.marking is not None:
                m = ks.sync()
                t = ks.now
                if reason == "until" and until > t:
                    t = until
                if m is not self.state.marking or t != self.state.time:
                    self.state = State(m, t)
            self.steps = first + done
            self._done = offset + done
            if last is not None:
                self._last = element(*last)
        return done, reason, bp

    # -- the enabling cache ---------------------------------------------------
    # Per transition instance, the list of its enabled bindings in the current
    # marking (timed: ``(binding, ready time)`` pairs).  After a step of t only
    # the transition instances that read a place t writes are recomputed (the
    # dependency matrix of the compiled net); the cache is keyed on the
    # identity of the marking tuple, so any outside change of ``state`` makes
    # it recompute everything.
    def _refresh(self, marking: tuple) -> list[list]:
        cache = [list(c.enum(marking)) for c in self.net._compiled]
        self._cache, self._cache_marking = cache, marking
        return cache

    def _affected(self) -> list[tuple[int, ...]]:
        trs = self.net.transitions
        return [tuple(u.index for u in trs if u.reads & t.writes) for t in trs]

    def _loop_reference(self, steps: int | None, until: Any) -> tuple[int, str, str | None]:
        """The simulator before the dependency index (``backend="reference"``): kept as
        the reference the faster paths are tested against, and for the benchmark."""
        # Long by design: the reference loop, kept as it was so that the faster paths are checked against it step for step.
        net = self.net
        comp = net._compiled
        trs = net.transitions
        groups = [g for _, g in net._groups]
        rnd = self._rng.random
        triggers = self._triggers
        log = self.log
        by_transition = self.policy == "transition"
        timed = net.is_timed
        # untimed, one priority, uniform over binding elements: no candidate lists
        fast = not timed and not by_transition and len(groups) == 1
        affected = self._affected_cache
        if affected is None:
            affected = self._affected_cache = self._affected()
        limit = -1 if steps is None else steps
        self._done = done = 0
        state = self.state
        if until is not None and state.time > until:
            return 0, "until", None
        m = state.marking
        cache = self._cache if self._cache_marking is m else self._refresh(m)
        reason, bp = "steps", None
        BE = BindingElement
        first = self.steps
        be = None
        ok = False
        try:
            while done != limit:
                if timed:
                    now = state.time
                    t = None
                    for lst in cache:
                        for _, rt in lst:
                            if t is None or rt < t:
                                t = rt
                    if t is None:
                        reason = "dead"
                        break
                    if t < now:
                        t = now
                    if until is not None and t > until:
                        if until > now:
                            state = state.replace(time=until)
                        reason = "until"
                        break
                    for group in groups:
                        cands = [(j, [b for b, rt in cache[j] if rt <= t]) for j in group if cache[j]]
                        cands = [(j, c) for j, c in cands if c]
                        if cands:
                            break
                elif fast:
                    t = 0
                    total = 0
                    for lst in cache:
                        total += len(lst)
                    if not total:
                        reason = "dead"
                        break
                    r = int(rnd() * total)
                    j = 0
                    for lst in cache:
                        if r < len(lst):
                            b = lst[r]
                            break
                        r -= len(lst)
                        j += 1
                else:
                    t = 0
                    cands = None
                    for group in groups:
                        cands = [(j, cache[j]) for j in group if cache[j]]
                        if cands:
                            break
                    if not cands:
                        reason = "dead"
                        break
                if not fast:
                    if by_transition or len(cands) == 1:
                        j, c = cands[int(rnd() * len(cands))]
                        b = c[int(rnd() * len(c))]
                    else:
                        r = int(rnd() * sum(len(c) for _, c in cands))
                        for j, c in cands:
                            if r < len(c):
                                b = c[r]
                                break
                            r -= len(c)
                m = comp[j].apply(m, b, t)
                for k in affected[j]:
                    cache[k] = list(comp[k].enum(m))
                state = State(m, t)
                be = BE(trs[j], b)
                done += 1
                if log is not None:
                    log.append(LogEntry(first + done, t, be))
                mons = triggers[j]
                if mons:
                    hit = _notify(mons, net, be, state)
                    if hit is not None:
                        reason, bp = "breakpoint", hit
                        break
            ok = True
        finally:
            self.state = state
            self.steps = first + done
            self._done = done
            if be is not None:
                self._last = be
            self._cache_marking = state.marking if ok else None
        return done, reason, bp

    # -- the Python path on the dependency index --------------------------------
    # Per transition instance, the prefixes of its enabled bindings in the current
    # marking (timed: ``(prefix, ready time)`` pairs), each standing for ``mult``
    # bindings (:mod:`cpn.sim_index`), their count, and (timed) their earliest
    # ready time; ``active`` lists, in index order, the transition instances with
    # an enabled binding.  After a step of j only ``affected[j]`` are enumerated
    # again.  The choices are those of :meth:`_loop_reference`: the same random
    # numbers pick the same binding elements.
    def _prefresh(self, marking: tuple) -> tuple:
        ix = self._index
        timed = self.net.is_timed
        ent: list[list] = []
        cnt: list[int] = []
        minrt: list[Any] = []
        maxrt: list[Any] = []
        active: list[int] = []
        for j, plan in enumerate(ix.plans):
            lst = list(plan.enum(marking))
            ent.append(lst)
            cnt.append(len(lst) * plan.mult)
            if timed:
                minrt.append(min(rt for _, rt in lst) if lst else None)
                maxrt.append(max(rt for _, rt in lst) if lst else None)
            if lst:
                active.append(j)
        pc = (ent, cnt, minrt, maxrt, active, [sum(cnt)])
        self._pcache, self._pcache_marking = pc, marking
        return pc

    def _loop_python(self, steps: int | None, until: Any) -> tuple[int, str, str | None]:
        # Long by design: the Python path's hot loop, inlined so that a step costs no extra calls.
        net = self.net
        ix = self._index
        comp = net._compiled
        trs = net.transitions
        plans = ix.plans
        enums = [pl.enum for pl in plans]
        mults = [pl.mult for pl in plans]
        combos = [None if not pl.extra else pl.combos for pl in plans]
        prio = ix.priority
        affected = ix.affected
        ngroups = len(ix.groups)
        rnd = self._rng.random
        triggers = self._triggers
        log = self.log
        by_transition = self.policy == "transition"
        timed = net.is_timed
        fast = not timed and not by_transition and ngroups == 1
        limit = -1 if steps is None else steps
        done = 0
        self._done = self._offset
        state = self.state
        if until is not None and state.time > until:
            return 0, "until", None
        m = mk = state.marking  # mk, now: the state after the last finished step
        now = state.time
        pc = self._pcache if self._pcache_marking is m else self._prefresh(m)
        ent, cnt, minrt, maxrt, active, tot = pc
        total = tot[0]
        reason, bp = "steps", None
        BE = BindingElement
        tnew = tuple.__new__
        first = self.steps
        lj = -1  # the last step's transition instance and binding
        lb = None
        moved = False  # the clock moved on to *until*
        ok = False
        switch = self._switch_at
        insort = _insort
        try:
            while done != limit:
                if done == switch:
                    reason = "switch"
                    break
                if timed:
                    if not active:
                        reason = "dead"
                        break
                    # Explicit loops: on lists this short, a comprehension or min() costs
                    # several times the work it does.
                    t = minrt[active[0]]
                    for j in active:
                        if minrt[j] < t:
                            t = minrt[j]
                    if t < now:
                        t = now
                    if until is not None and t > until:
                        if until > now:
                            now = until
                            moved = True
                        reason = "until"
                        break
                    best = None  # the highest priority (least number) ready at t
                    if ngroups > 1:
                        for j in active:
                            if minrt[j] <= t and (best is None or prio[j] < best):
                                best = prio[j]
                    # the bindings ready at t, counted; listed for the chosen instance only
                    # (all of an instance's prefixes are ready when its latest one is)
                    ready = []
                    counts = []
                    csum = 0
                    for j in active:
                        if minrt[j] <= t and (best is None or prio[j] == best):
                            if maxrt[j] <= t:
                                c = len(ent[j]) * mults[j]
                            else:
                                c = 0
                                for _, rt in ent[j]:
                                    if rt <= t:
                                        c += 1
                                c *= mults[j]
                            ready.append(j)
                            counts.append(c)
                            csum += c
                    if by_transition or len(ready) == 1:
                        i = int(rnd() * len(ready))
                        j = ready[i]
                        k = int(rnd() * counts[i])
                    else:
                        r = int(rnd() * csum)
                        i = 0
                        for c in counts:
                            if r < c:
                                break
                            r -= c
                            i += 1
                        j = ready[i]
                        k = r
                    lst = ent[j]
                    cb = combos[j]
                    if cb is not None:
                        k, kc = divmod(k, mults[j])
                    if maxrt[j] <= t:
                        b = lst[k][0]
                    else:  # the k-th of the ready prefixes
                        for b, rt in lst:
                            if rt <= t:
                                if not k:
                                    break
                                k -= 1
                    if cb is not None:
                        b = b + cb[kc]
                else:
                    t = 0
                    if not active:
                        reason = "dead"
                        break
                    if fast:
                        r = int(rnd() * total)
                        for j in active:
                            c = cnt[j]
                            if r < c:
                                break
                            r -= c
                        k = r
                    else:
                        cands = active
                        if ngroups > 1 and len(active) > 1:
                            best = min([prio[j] for j in active])
                            cands = [j for j in active if prio[j] == best]
                        if by_transition or len(cands) == 1:
                            j = cands[int(rnd() * len(cands))]
                            k = int(rnd() * cnt[j])
                        else:
                            r = int(rnd() * sum([cnt[j] for j in cands]))
                            for j in cands:
                                c = cnt[j]
                                if r < c:
                                    break
                                r -= c
                            k = r
                    cb = combos[j]
                    if cb is None:
                        b = ent[j][k]
                    else:
                        mu = mults[j]
                        b = ent[j][k // mu] + cb[k % mu]
                m = comp[j].apply(m, b, t)
                for a in affected[j]:
                    lst = list(enums[a](m))
                    old = cnt[a]
                    c = len(lst) * mults[a]
                    ent[a] = lst
                    cnt[a] = c
                    total += c - old
                    if timed and lst:
                        lo = hi = lst[0][1]
                        if len(lst) > 1:
                            for _, rt in lst:
                                if rt < lo:
                                    lo = rt
                                elif rt > hi:
                                    hi = rt
                        minrt[a] = lo
                        maxrt[a] = hi
                    if not old:
                        if c:
                            insort(active, a)
                    elif not c:
                        active.remove(a)
                mk = m
                now = t
                lj = j
                lb = b
                done += 1
                # the State and BindingElement objects only when someone looks
                # (tuple.__new__: State(m, t), BindingElement(...) without their __new__)
                if log is not None:
                    log.append(LogEntry(first + done, t, tnew(BE, (trs[j], b))))
                mons = triggers[j]
                if mons:
                    hit = _notify(mons, net, tnew(BE, (trs[j], b)), tnew(State, (m, t)))
                    if hit is not None:
                        reason, bp = "breakpoint", hit
                        break
            ok = True
        finally:
            tot[0] = total
            if done or moved:
                state = tnew(State, (mk, now))
            self.state = state
            self.steps = first + done
            self._done = self._offset + done
            if lj >= 0:
                self._last = tnew(BE, (trs[lj], lb))
            self._pcache_marking = state.marking if ok else None
        return done, reason, bp
