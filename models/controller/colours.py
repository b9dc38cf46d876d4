"""The colour sets of the controller model.

=========  ===========================================  =====================================
name       values                                       meaning
=========  ===========================================  =====================================
CID        int 0..99                                    command number (1 = first)
KIND       enum of :data:`~.config.KINDS`               operator command kind
ARG        list of int                                  command argument (point, axis, ...)
POSE       list of real                                 joint pose, deg / mm, rounded 0.01
QLIST      list of POSE                                 joint targets (jog, replay: the file)
CMD        CID * KIND * ARG                             an operator command
GOAL       CID * KIND * POSE * ARG * QLIST * POSE       a move: from-pose, targets and the
                                                        planning settings ``(vmax, amax,
                                                        tool, fx, fy, fz)`` (the plan key
                                                        of the interpolator; the speed
                                                        override is the card's business)
SETUP      INT * REAL * REAL * REAL * POSE * QLIST      the host's validated settings:
                                                        override %, vmax, amax, tool length,
                                                        user frame ``(x, y, z)``, soft limits
                                                        ``((lo, hi), ...)`` (token units)
MODE       enum of :data:`~.config.MODES`               operating mode
MOVING     CID * INT * STRING * POSE * INT * INT        the card's running segment: id, line,
                                                        start (counts), start time, duration
LOG        list of STRING                               co-simulation: what the software card
                                                        was sent
FILE       STRING * QLIST                               the teach file: its name, its positions
MOTION     GOAL * INT                                   a move being streamed: next segment
RESULT     CID * STRING                                 a command's outcome ("done", "unsafe
                                                        ...", "unreachable", "estop", "fault")
REQ        CID * INT * STRING                           a host request: segment number (-1:
                                                        motion-done query, -2: online
                                                        command) and the PMAC text
RID        CID * INT                                    a request id ``(cid, k)``: what the
                                                        host is waiting for
RESP       CID * INT * STRING                           a PMAC response: "ok", "done", "fault"
LAST       CID * INT * STRING                           the PMAC's last request and reply
VARS       INT * INT * REAL                             PMAC variables: override %, M1, tool
                                                        length P101 (mm)
=========  ===========================================  =====================================

In the timed net every colour set is timed (untimed tokens would also do,
but one rule is simpler to read).

>>> cs = colour_sets()
>>> (1, "line", (1,)) in cs.CMD, cs.CMD.timed, colour_sets(timed=True).REQ.timed
(True, False, True)
"""

from __future__ import annotations

import functools
from typing import NamedTuple

from cpn import colours
from cpn.colours import ColourSet

from .config import KINDS, MODES

__all__ = ["ColourSets", "colour_sets"]


class ColourSets(NamedTuple):
    """The colour sets of one (timed or untimed) controller net."""

    UNIT: ColourSet
    BOOL: ColourSet
    INT: ColourSet
    CID: ColourSet
    KIND: ColourSet
    ARG: ColourSet
    POSE: ColourSet
    QLIST: ColourSet
    CMD: ColourSet
    SCRIPT: ColourSet
    GOAL: ColourSet
    MOTION: ColourSet
    RESULT: ColourSet
    REQ: ColourSet
    RID: ColourSet
    RESP: ColourSet
    LAST: ColourSet
    VARS: ColourSet
    SETUP: ColourSet
    MODE: ColourSet
    STRING: ColourSet
    MOVING: ColourSet
    LOG: ColourSet
    FILE: ColourSet


@functools.lru_cache(maxsize=2)
def colour_sets(timed: bool = False) -> ColourSets:
    """The colour sets, timed or not (built once per flavour)."""
    t = timed
    UNIT = colours.unit("UNIT", timed=t)
    BOOL = colours.boolean("BOOL", timed=t)
    INT = colours.integer("INT", timed=t)
    STRING = colours.string("STRING", timed=t)
    CID = colours.integer("CID", 0, 99, timed=t)
    KIND = colours.enum("KIND", *KINDS, timed=t)
    ARG = colours.list_of("ARG", colours.INT, timed=t)
    POSE = colours.list_of("POSE", colours.REAL, timed=t)
    QLIST = colours.list_of("QLIST", POSE, timed=t)
    CMD = colours.product("CMD", CID, KIND, ARG, timed=t)
    SCRIPT = colours.list_of("SCRIPT", CMD, timed=t)
    GOAL = colours.product("GOAL", CID, KIND, POSE, ARG, QLIST, POSE, timed=t)
    MOTION = colours.product("MOTION", GOAL, INT, timed=t)
    RESULT = colours.product("RESULT", CID, STRING, timed=t)
    REQ = colours.product("REQ", CID, INT, STRING, timed=t)
    RID = colours.product("RID", CID, INT, timed=t)
    RESP = colours.product("RESP", CID, INT, STRING, timed=t)
    LAST = colours.product("LAST", CID, INT, STRING, timed=t)
    VARS = colours.product("VARS", INT, INT, colours.REAL, timed=t)
    SETUP = colours.product("SETUP", colours.INT, colours.REAL, colours.REAL, colours.REAL, POSE, QLIST,
                            timed=t)
    MODE = colours.enum("MODE", *MODES, timed=t)
    MOVING = colours.product("MOVING", CID, colours.INT, colours.STRING, POSE, colours.INT, colours.INT, timed=t)
    LOG = colours.list_of("LOG", colours.STRING, timed=t)
    FILE = colours.product("FILE", colours.STRING, QLIST, timed=t)
    return ColourSets(UNIT, BOOL, INT, CID, KIND, ARG, POSE, QLIST, CMD, SCRIPT, GOAL, MOTION,
                      RESULT, REQ, RID, RESP, LAST, VARS, SETUP, MODE, STRING, MOVING, LOG, FILE)
