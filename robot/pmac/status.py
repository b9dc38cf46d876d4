"""Status words reported by ``#n?`` (motor) and ``&n??`` (coordinate system).

``#n?`` answers 12 hex digits: two 24-bit words, bit positions as in the
Turbo PMAC motor status (word 1 is X:$0000B0, word 2 Y:$0000C0).  Bits the
model sets (all others read 0):

========  ===  =========================================================
word      bit  meaning
========  ===  =========================================================
1         23   motor activated (always)
1         19   amplifier enabled (loop closed)
1         18   open-loop mode (killed)
1         17   move timer active (jog, home, abort or program move)
1         16   integration mode (Ixx34 = 1)
1         13   desired velocity zero
1         12   abort deceleration in progress
1         10   home search in progress
2         23-20 coordinate system number - 1 (when assigned)
2         15   assigned to a coordinate system
2         10   home complete
2         2    fatal following error (set on trip, cleared on re-enable)
2         1    warning following error (beyond Ixx12)
2         0    in position: loop closed, no move, desired velocity zero
               and |following error| < Ixx28 / 16
========  ===  =========================================================

``&n??`` answers 18 hex digits (three words).  This layout is the model's
own, not the card's:

========  ===  =========================================================
1         0    running program
1         1    single-step mode
1         3    move specified by time (TM mode)
1         4    program feed hold in progress
2         0    run-time error (the program stopped on an error or fault)
3         0    all motors in position
========  ===  =========================================================

>>> from robot.pmac.card import Card
>>> card = Card()
>>> card.tick()
>>> motor_status(card, 1)
'892000000001'
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from robot.pmac.card import Card
    from robot.pmac.motor import Motor

__all__ = ["motor_status_bits", "motor_status", "cs_status", "in_position"]


def in_position(card: "Card", motor: "Motor") -> bool:
    """The card's in-position test for ``motor``."""
    band = card.vars.motor(motor.number, 28) / 16.0
    return (
        motor.closed_loop
        and not motor.moving
        and abs(motor.v_cmd) < 1e-9
        and abs(motor.following_error) < band
    )


def motor_status_bits(card: "Card", n: int) -> tuple[int, int]:
    """The two status words of motor ``n`` as integers."""
    m = card.motors[n]
    w1 = 1 << 23
    if m.closed_loop:
        w1 |= 1 << 19
    else:
        w1 |= 1 << 18
    if m.moving:
        w1 |= 1 << 17
    if card.vars.motor(n, 34) == 1.0:
        w1 |= 1 << 16
    if abs(m.v_cmd) < 1e-9:
        w1 |= 1 << 13
    if m.aborting:
        w1 |= 1 << 12
    if m.homing is not None:
        w1 |= 1 << 10
    w2 = 0
    cs = card.cs_of(n)
    if cs is not None:
        w2 |= ((cs.number - 1) & 0xF) << 20
        w2 |= 1 << 15
    if m.home_complete:
        w2 |= 1 << 10
    if m.fatal_fe:
        w2 |= 1 << 2
    if m.warning_fe:
        w2 |= 1 << 1
    if in_position(card, m):
        w2 |= 1
    return w1, w2


def motor_status(card: "Card", n: int) -> str:
    """``#n?`` reply: 12 hex digits."""
    w1, w2 = motor_status_bits(card, n)
    return f"{w1:06X}{w2:06X}"


def cs_status(card: "Card", x: int) -> str:
    """``&x??`` reply: 18 hex digits."""
    cs = card.coord_systems[x]
    w1 = w2 = w3 = 0
    if cs.running:
        w1 |= 1
    if cs.single_step:
        w1 |= 1 << 1
    if cs.timed:
        w1 |= 1 << 3
    if cs.running and cs.hold:
        w1 |= 1 << 4
    if cs.runtime_error:
        w2 |= 1
    if all(in_position(card, m) for m in cs.motors()) and not cs.running:
        w3 |= 1
    return f"{w1:06X}{w2:06X}{w3:06X}"
