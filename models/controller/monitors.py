"""Performance measures of the timed controller, and the latency what-if study.

Times are **microseconds** (the timed net's unit).  The measures are computed
from a simulation log (:class:`cpn.simulator.Simulator` with ``log=True``):
plain functions over the logged binding elements, so they observe the run
from outside and never touch the engine.

* **segment cycle time** -- time between the starts of consecutive segments
  of one move at the PMAC (``PMAC'Execute``); equals the segment's planned
  time (``path.segment_times``: at most the 35 ms Cartesian period, 8 ms in
  joint space), stretched by the card's speed override, unless the buffer
  ran dry;
* **round trip** -- host ``Communication'Send`` of a segment to the host's
  ``Interpolation'Segment Acked`` (2 x latency + the card's reply time, plus
  any wait for a free buffer slot);
* **underrun** -- a segment that started later than the end of the previous
  one (the servo loop found the buffer empty); the starvation time is summed;
* **buffer level** -- the time-weighted mean and the maximum number of
  segments in ``PMAC'Buffer``.

:func:`replicate` runs independent seeded simulations; :func:`what_if_latency`
sweeps the link latency and :func:`plot_what_if` draws underruns and cycle
time against it (matplotlib).  Confidence intervals are Student-t intervals
(:func:`mean_ci`; ``analysis.performance.confidence_interval`` gives the same
numbers, but model code does not import ``analysis``).

>>> m = measures(simulate(seed=1))
>>> round(m.cycle_mean_cart / 1000, 2), round(m.cycle_mean_joint / 1000, 1), m.underruns
(34.15, 8.0, 0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Iterable, NamedTuple, Sequence

import numpy as np

import cpn
from cpn.simulator import Simulator

__all__ = ["Measures", "MeanCI", "WhatIf", "simulate", "measures", "replicate", "mean_ci", "what_if_latency",
           "plot_what_if"]

# two-sided 95 % Student-t quantiles, df = 1..30 (beyond: 1.96)
_T975 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
         2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
         2.052, 2.048, 2.045, 2.042)


class MeanCI(NamedTuple):
    """A mean with its 95 % half width, over ``n`` runs; ``missing`` runs had no value."""

    mean: float
    half_width: float
    n: int
    missing: int


_SERVO_TICK_US = 443   # one servo period (I10 = 442.71 us), rounded up


def monitors(net: cpn.Net) -> list:
    """The engine monitors ``cpn simulate models.controller:timed_net`` attaches.

    * ``Cartesian cycle (us)`` and ``joint cycle (us)`` -- the time between
      the starts of consecutive segments of one move at the card
      (``PMAC'Execute``, or ``Card Cycle'Motion Program`` with the card's own
      cycle): the segment cycle time, for Cartesian segments (planned longer
      than the joint period) and joint-space ones;
    * ``round trip (us)`` -- a segment's ``Send`` to its ``Segment Acked`` on
      the host;
    * ``underrun`` -- per segment after the first of a move: 1 if it started
      later than the previous one ended (the buffer ran dry), else 0 (its sum is
      the number of underruns, its average their share);
    * ``buffer level`` (time-weighted), ``segments executed``, ``requests sent``,
      ``messages lost``.

    Each call makes fresh monitors (replications do not share their state).

    >>> import models.controller as mc
    >>> [m.name for m in monitors(mc.timed_net())]  # doctest: +NORMALIZE_WHITESPACE
    ['Cartesian cycle (us)', 'joint cycle (us)', 'round trip (us)', 'underrun', 'buffer level',
     'segments executed', 'requests sent', 'messages lost']
    """
    # Long by design: the controller's monitors, one per measured quantity.
    from cpn.monitors import CountTransitionOccurrences, DataCollection, MarkingSize

    names = {t.name for t in net.transitions}
    execute = "PMAC'Execute 1" if "PMAC'Execute 1" in names else "Card Cycle'Motion Program 1"
    tol = _SERVO_TICK_US if execute.startswith("Card Cycle") else 0
    last: dict[str, tuple[int, int, int]] = {}          # "seg" -> (cid, start, duration)
    override = [100.0]
    sent: dict[tuple[int, int], int] = {}

    def segment(be, state) -> "tuple[int, int, int] | None":
        """(cycle time, underrun, previous duration) of the segment starting now, or None."""
        b, t = be.binding, int(state.time)
        if be.transition.name != execute:
            if str(b.get("line", "")).startswith("%"):
                override[0] = float(str(b["line"])[1:])
            return None
        dur = int(round(_tm_us(b["line"]) * 100 / override[0]))
        prev = last.get("seg")
        last["seg"] = (b["c"], t, dur)
        if prev is None or prev[0] != b["c"] or b["k"] == 0:
            return None
        return t - prev[1], int(t > prev[1] + prev[2] + tol), prev[2]

    cache: list = [None, None]        # the step's binding element (kept: its id stays unique), result

    def seg_once(be, state):
        if cache[0] is not be:
            cache[0], cache[1] = be, segment(be, state)
        return cache[1]

    joint_us = 8_000        # segments planned at most this long are joint-space ones

    def cart(be, state):
        r = seg_once(be, state)
        return None if r is None or r[2] <= joint_us else r[0]

    def joint(be, state):
        r = seg_once(be, state)
        return None if r is None or r[2] > joint_us else r[0]

    def underrun(be, state):
        r = seg_once(be, state)
        return None if r is None else r[1]

    def round_trip(be, state):
        b, t = be.binding, int(state.time)
        if be.transition.name == "Communication'Send 1":
            if b["k"] >= 0:
                sent[(b["c"], b["k"])] = t
            return None
        t0 = sent.pop((b["c"], b["k"]), None)
        return None if t0 is None else t - t0

    on = [execute, "PMAC'Online Command 1"]
    return [DataCollection("Cartesian cycle (us)", cart, transitions=on),
            DataCollection("joint cycle (us)", joint, transitions=on),
            DataCollection("round trip (us)", round_trip,
                           transitions=["Communication'Send 1", "Interpolation'Segment Acked 1"]),
            DataCollection("underrun", underrun, transitions=on),
            MarkingSize("PMAC'Buffer 1", name="buffer level"),
            CountTransitionOccurrences(execute, name="segments executed"),
            CountTransitionOccurrences("Communication'Send 1", name="requests sent"),
            DataCollection("messages lost", lambda be, s: 1,
                           transitions=["Communication'Lose Request 1", "Communication'Lose Response 1"])]


def mean_ci(values: Sequence[float]) -> MeanCI:
    """Mean and 95 % Student-t half width of the finite values.

    Non-finite values (a run without the measure, e.g. no joint move: ``nan``)
    are left out and counted in ``missing``; the half width is ``nan`` for
    fewer than 2 values.

    >>> r = mean_ci([1.0, 2.0, 3.0, 4.0])
    >>> round(r.mean, 3), round(r.half_width, 3), r.n, r.missing
    (2.5, 2.054, 4, 0)
    >>> mean_ci([1.0, float("nan"), 3.0])
    MeanCI(mean=2.0, half_width=12.706, n=2, missing=1)
    """
    x = np.asarray(list(values), float)
    ok = np.isfinite(x)
    missing = int(x.size - ok.sum())
    x = x[ok]
    if x.size == 0:
        return MeanCI(math.nan, math.nan, 0, missing)
    if x.size < 2:
        return MeanCI(float(x.mean()), math.nan, 1, missing)
    t = _T975[x.size - 2] if x.size - 1 <= len(_T975) else 1.96
    return MeanCI(float(x.mean()), float(t * x.std(ddof=1) / math.sqrt(x.size)), int(x.size), missing)


@dataclass(frozen=True)
class Measures:
    """The measures of one timed run (microseconds)."""

    cycles_cart: tuple[int, ...]
    cycles_joint: tuple[int, ...]
    round_trips: tuple[int, ...]
    underruns: int
    starvation_us: int
    buffer_mean: float
    buffer_max: int
    makespan_us: int

    @property
    def cycle_mean_cart(self) -> float:
        return float(np.mean(self.cycles_cart)) if self.cycles_cart else math.nan

    @property
    def cycle_mean_joint(self) -> float:
        return float(np.mean(self.cycles_joint)) if self.cycles_joint else math.nan

    @property
    def round_trip_mean(self) -> float:
        return float(np.mean(self.round_trips)) if self.round_trips else math.nan


def simulate(net: cpn.Net | None = None, seed: int = 1, latency_us: int | None = None,
             max_steps: int = 1_000_000) -> list:
    """Simulate the timed net to its end; the log (list of ``LogEntry``)."""
    if net is None:
        from . import net as make_net

        net = make_net(timed=True, latency_us=latency_us)
    sim = Simulator(net, seed=seed, log=True)
    sim.run(steps=max_steps)
    return list(sim.log)


def _tm_us(line: str) -> int:
    from robot.pmac.program import parse_program_line

    for s in parse_program_line(line, 0)[0]:
        if s.op == "TM":
            return int(round(float(s.args[0][1]) * 1000))
    return 0


def measures(log: Iterable[Any], joint_period_us: int = 8_000) -> Measures:
    """The :class:`Measures` of a simulation log of the timed controller net."""
    cart: list[int] = []
    joint: list[int] = []
    rtts: list[int] = []
    underruns, starve = 0, 0
    prev: dict[int, tuple[int, int]] = {}      # cid -> (start, duration) of the last segment
    sent: dict[tuple[int, int], int] = {}
    level, last_t, area, lmax = 0, 0, 0.0, 0
    override = 100.0                            # the card's % (time base), set by "%v"
    end = 0
    for e in log:
        t, be = int(e.time), e.binding_element
        name = be.transition.name
        if name == "Communication'Expire Timer 1":    # housekeeping after the reply: not a measure
            continue
        b = be.binding
        end = t
        area += level * (t - last_t)
        last_t = t
        if name == "Communication'Send 1" and b["k"] >= 0:
            sent[(b["c"], b["k"])] = t
        elif name == "Interpolation'Segment Acked 1":
            t0 = sent.pop((b["c"], b["k"]), None)
            if t0 is not None:
                rtts.append(t - t0)
        elif name == "PMAC'Store Segment 1":
            level += 1
            lmax = max(lmax, level)
        elif name in ("PMAC'Following Error 1", "Card Cycle'Trip Card 1", "PMAC'E-Stop Interlock 1"):
            level = 0
        elif name == "PMAC'Online Command 1" and str(b["line"]).startswith("%"):
            override = float(str(b["line"])[1:])
        elif name in ("PMAC'Execute 1", "Card Cycle'Motion Program 1"):
            level -= 1
            c, dt = b["c"], int(round(_tm_us(b["line"]) * 100 / override))
            if c in prev and b["k"] > 0:
                start, dur = prev[c]
                cyc = t - start
                (joint if dur <= joint_period_us else cart).append(cyc)
                # the card cycle starts a segment at the first servo tick after the
                # previous one ended: up to one servo period late is no underrun
                tol = _SERVO_TICK_US if name == "Card Cycle'Motion Program 1" else 0
                if t > start + dur + tol:
                    underruns += 1
                    starve += t - (start + dur)
            prev[c] = (t, dt)
    return Measures(tuple(cart), tuple(joint), tuple(rtts), underruns, starve,
                    area / end if end else 0.0, lmax, end)


def replicate(replications: int = 5, seed: int = 1, latency_us: int | None = None,
              net: cpn.Net | None = None) -> list[Measures]:
    """:func:`measures` of ``replications`` runs with seeds spawned from ``seed``."""
    if net is None:
        from . import net as make_net

        net = make_net(timed=True, latency_us=latency_us)
    seeds = np.random.SeedSequence(seed).spawn(replications)
    return [measures(simulate(net, seed=int(s.generate_state(1)[0]))) for s in seeds]


@dataclass(frozen=True)
class WhatIf:
    """Result of :func:`what_if_latency`: per latency, a :class:`MeanCI` per measure."""

    latencies_us: tuple[int, ...]
    underruns: tuple[MeanCI, ...]
    starvation_us: tuple[MeanCI, ...]
    cycle_cart_us: tuple[MeanCI, ...]
    cycle_joint_us: tuple[MeanCI, ...]
    round_trip_us: tuple[MeanCI, ...]
    makespan_us: tuple[MeanCI, ...]
    runs: tuple[tuple[Measures, ...], ...] = field(repr=False, default=())

    def table(self) -> str:
        """A plain-text table of the study (``(k missing)``: runs without that measure)."""
        rows = ["latency_ms  underruns        cycle_cart_ms  cycle_joint_ms  round_trip_ms  makespan_s"]
        missing = 0
        for i, lat in enumerate(self.latencies_us):
            u, cc, cj = self.underruns[i], self.cycle_cart_us[i], self.cycle_joint_us[i]
            rt, mk = self.round_trip_us[i], self.makespan_us[i]
            rows.append(f"{lat / 1000:10.1f}  {u[0]:7.1f}+-{_hw(u[1]):<6.1f} {cc[0] / 1000:13.2f}  "
                        f"{cj[0] / 1000:14.2f}  {rt[0] / 1000:13.2f}  {mk[0] / 1e6:10.3f}")
            missing += sum(getattr(v, "missing", 0) for v in (u, cc, cj, rt, mk))
        if missing:
            rows.append(f"({missing} run values missing: runs without that measure are left out)")
        return "\n".join(rows)


def _hw(h: float) -> float:
    return 0.0 if math.isnan(h) else h


def what_if_latency(latencies: Sequence[int], replications: int = 3, seed: int = 1,
                    **net_options: Any) -> WhatIf:
    """Sweep the one-way link latency (microseconds) and measure underruns and cycle times."""
    from . import net as make_net

    cols: dict[str, list] = {k: [] for k in ("u", "s", "cc", "cj", "rt", "mk")}
    runs = []
    for lat in latencies:
        ms_ = replicate(replications, seed, net=make_net(timed=True, latency_us=int(lat), **net_options))
        runs.append(tuple(ms_))
        cols["u"].append(mean_ci([m.underruns for m in ms_]))
        cols["s"].append(mean_ci([m.starvation_us for m in ms_]))
        cols["cc"].append(mean_ci([m.cycle_mean_cart for m in ms_]))
        cols["cj"].append(mean_ci([m.cycle_mean_joint for m in ms_]))
        cols["rt"].append(mean_ci([m.round_trip_mean for m in ms_]))
        cols["mk"].append(mean_ci([m.makespan_us for m in ms_]))
    return WhatIf(tuple(int(x) for x in latencies), tuple(cols["u"]), tuple(cols["s"]), tuple(cols["cc"]),
                  tuple(cols["cj"]), tuple(cols["rt"]), tuple(cols["mk"]), tuple(runs))


def plot_what_if(result: WhatIf) -> Any:
    """A matplotlib Figure: underruns and mean segment cycle time against link latency."""
    from matplotlib.figure import Figure  # no pyplot: leaves the user's backend alone

    lat = np.array(result.latencies_us) / 1000
    fig = Figure(figsize=(10, 4))
    ax1, ax2 = fig.subplots(1, 2)
    u = np.array(result.underruns)
    ax1.errorbar(lat, u[:, 0], yerr=np.nan_to_num(u[:, 1]), marker="o", capsize=3)
    ax1.set_xlabel("one-way link latency (ms)")
    ax1.set_ylabel("buffer underruns per run")
    ax1.set_title("PMAC buffer underruns")
    for key, label in (("cycle_cart_us", "Cartesian (35 ms period)"), ("cycle_joint_us", "joint (8 ms period)")):
        c = np.array(getattr(result, key)) / 1000
        ax2.errorbar(lat, c[:, 0], yerr=np.nan_to_num(c[:, 1]), marker="o", capsize=3, label=label)
    ax2.set_xlabel("one-way link latency (ms)")
    ax2.set_ylabel("mean segment cycle time (ms)")
    ax2.set_title("Segment cycle time")
    ax2.legend()
    fig.tight_layout()
    return fig
