"""Trajectory planning and interpolation, and streaming the segments to the card.

``Plan`` runs the real planner (:meth:`RobotContext.plan`: :func:`robot.path.line_path`
/ :func:`~robot.path.arc_path` + :func:`robot.jointpath.cartesian_to_joint`
for Cartesian moves, :func:`robot.trajectory.lspb` for joint-space ones) and
hands the goal to the safety check.  Once approved, the goal becomes a
``Motion`` that streams one PMAC motion-program line per segment
(``TM35X..Y..Z..A..``) through the link, **one request outstanding at a time**
(PComm32's synchronous ``PmacGetResponse``), then asks ``??`` (motion done)
and reports the result.  The plan itself stays in the context's cache; tokens
carry the goal (the plan key) and a segment index only.

``Start`` is also where the mode observer sits: a move whose kind the
operating mode (``Mode``, set by the System module) does not allow
(:func:`.config.allowed`) is put on ``Wrong Mode`` -- a place that must never
be marked (property ``mode_motion``).

Ports
-----
========  ======  =========  ==============================================
port      colour  direction  meaning
========  ======  =========  ==============================================
Goal      GOAL    In         a move from kinematics or teach
Planned   GOAL    Out        a planned move, for the safety check
Approved  GOAL    In         a move the safety check approved
Request   REQ     Out        ``(cid, k, "TM35X..")`` segment ``k``; ``(cid, -1, "??")``
Response  RESP    In         ``(cid, k, "ok"|"fault: ..")``; ``(cid, -1, "done"|"fault: ..")``
Pose      POSE    I/O        the commanded pose, set to the move's end when it is done
Result    RESULT  Out        ``(cid, "done")``
Fault     RESP    Out        the card's fault reply, for the System module's fault latch
Mode      MODE    I/O        the operating mode (read by the observer)
========  ======  =========  ==============================================

>>> from models.controller.config import VERIFY
>>> from models.controller.context import RobotContext
>>> [t.name for t in module(VERIFY, RobotContext(VERIFY)).transitions]  # doctest: +NORMALIZE_WHITESPACE
['Plan', 'Start', 'Send Segment', 'Segment Acked', 'Segment Refused', 'Wait Motion',
 'Motion Done', 'Motion Fault']
"""

from __future__ import annotations

import cpn
from cpn import colours, ms, var

from .colours import colour_sets
from .config import Config, allowed
from .context import RobotContext

__all__ = ["module"]


def module(config: Config, ctx: RobotContext) -> cpn.Module:
    """The interpolation module."""
    cs = colour_sets(config.timed)
    m = cpn.Module("Interpolation")
    goal = m.place("Goal", cs.GOAL, port="in")
    planned = m.place("Planned", cs.GOAL, port="out")
    approved = m.place("Approved", cs.GOAL, port="in")
    request = m.place("Request", cs.REQ, port="out")
    response = m.place("Response", cs.RESP, port="in")
    pose = m.place("Pose", cs.POSE, port="io")
    result = m.place("Result", cs.RESULT, port="out")
    fault = m.place("Fault", cs.RESP, port="out")
    mode = m.place("Mode", cs.MODE, port="io")
    wrong = m.place("Wrong Mode", cs.GOAL)
    motion = m.place("Motion", cs.MOTION)
    ready = m.place("Ready", cs.UNIT, init=[()])
    waiting = m.place("Waiting", cs.GOAL)
    g, k, c = var("g", cs.GOAL), var("k", colours.INT), var("c", cs.CID)
    q, st = var("q", cs.POSE), var("st", colours.STRING)
    n, md = var("n", colours.INT), var("md", cs.MODE)
    m.declare(n)

    plan = m.transition("Plan", code=lambda g: ctx.n_segments(g), outputs=("n",))
    m.arc(goal, plan, g)
    m.arc(plan, planned, g)

    start = m.transition("Start")
    m.arc(approved, start, g)
    m.arc(mode, start, md, both=True)
    m.arc(start, motion, lambda g: (g, 0))
    m.arc(start, wrong, lambda g, md: ms() if allowed(md, g[1]) else ms(g))

    send = m.transition("Send Segment", guard=lambda g, k: k < ctx.n_segments(g))
    m.arc(motion, send, (g, k))
    m.arc(ready, send, None)
    m.arc(send, motion, lambda g, k: (g, k + 1))
    if config.timed and config.host_us:
        from .timing import host_delay

        m.arc(send, request, lambda g, k: (g[0], k, ctx.segment_line(g, k)),
              delay=lambda: host_delay(config.host_us))
    else:
        m.arc(send, request, lambda g, k: (g[0], k, ctx.segment_line(g, k)))

    acked = m.transition("Segment Acked", guard=lambda k, st: k >= 0 and st == "ok")
    m.arc(response, acked, (c, k, st))
    m.arc(acked, ready, None)

    refused = m.transition("Segment Refused",
                           guard=lambda c, k, st, g: k >= 0 and st.startswith("fault") and g[0] == c)
    m.arc(response, refused, (c, k, st))
    m.arc(motion, refused, (g, n))
    m.arc(refused, motion, lambda g: (g, ctx.n_segments(g)))
    m.arc(refused, ready, None)

    wait = m.transition("Wait Motion", guard=lambda g, k: k == ctx.n_segments(g))
    m.arc(motion, wait, (g, k))
    m.arc(ready, wait, None)
    m.arc(wait, request, lambda g: (g[0], -1, "??"))
    m.arc(wait, waiting, g)

    done = m.transition("Motion Done", guard=lambda c, k, st, g: k == -1 and st == "done" and g[0] == c)
    m.arc(response, done, (c, k, st))
    m.arc(waiting, done, g)
    m.arc(pose, done, q)
    m.arc(done, pose, lambda g, q: (ctx.goal_plan(g) or ((q, 0),))[-1][0])
    m.arc(done, result, lambda c: (c, "done"))
    m.arc(done, ready, None)

    failed = m.transition("Motion Fault",
                          guard=lambda c, k, st, g: k == -1 and st.startswith("fault") and g[0] == c)
    m.arc(response, failed, (c, k, st))
    m.arc(waiting, failed, g)
    m.arc(failed, fault, lambda c, st: (c, -1, st))
    m.arc(failed, ready, None)
    return m
