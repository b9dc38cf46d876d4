"""Stochastic timing of the timed controller: host latency, jitter and servo phase.

Every draw comes from the running simulator's seeded source
(:func:`cpn.simulator.current_random`), so a seed reproduces a run and
replications are independent.  Outside a simulation (a timed state space)
there is no random source and every delay is its **mean**, so exploration
stays deterministic.

The distributions (all times integer microseconds):

==================  ===========================================  ==============================
delay               distribution                                 why
==================  ===========================================  ==============================
one-way link        ``latency_us + Exp(mean jitter_us)``         a fixed bus / driver latency
                                                                 plus a heavy-tailed delay
                                                                 (host scheduling, bus
                                                                 arbitration)
host processing     ``Uniform(0, host_us)`` before each send     the host's timer granularity
                                                                 (a Windows timer tick is 1 ms)
card reply          ``servo_period_us + Uniform(0, servo_       the request waits for the
                    period_us)`` with ``servo_phase``            card's next servo interrupt:
                                                                 a uniform phase in the cycle
==================  ===========================================  ==============================

>>> link_delay(2000, 0), host_delay(0), reply_delay(442, False)
(2000, 0, 442)
>>> link_delay(2000, 500), host_delay(1000), reply_delay(442, True)    # no simulation: the means
(2500, 500, 663)
>>> import random
>>> from cpn.simulator import random_source
>>> with random_source(random.Random(1)):
...     draws = [link_delay(2000, 500) for _ in range(2000)]
>>> 2400 < sum(draws) / len(draws) < 2600, min(draws) >= 2000
(True, True)
"""

from __future__ import annotations

from cpn.simulator import current_random

__all__ = ["link_delay", "host_delay", "reply_delay"]


def link_delay(latency_us: int, jitter_us: int) -> int:
    """One-way link delay: ``latency_us`` plus an exponential jitter of mean ``jitter_us``."""
    if jitter_us <= 0:
        return int(latency_us)
    r = current_random()
    extra = jitter_us if r is None else r.expovariate(1.0 / jitter_us)
    return int(round(latency_us + extra))


def host_delay(host_us: int) -> int:
    """The host's processing time before it sends: uniform on ``[0, host_us]``."""
    if host_us <= 0:
        return 0
    r = current_random()
    return int(round(host_us / 2 if r is None else r.uniform(0, host_us)))


def reply_delay(servo_period_us: int, servo_phase: bool) -> int:
    """The card's reply time: one servo period, plus a uniform phase with ``servo_phase``."""
    if not servo_phase:
        return int(servo_period_us)
    r = current_random()
    return int(round(servo_period_us * (1.5 if r is None else 1.0 + r.random())))
