"""Teach / replay: record poses into real teach files, load them, replay them in joint space.

The teach file is a real ``robot.teach`` file (JSON, :func:`robot.teach.save` /
:func:`robot.teach.load`).  ``teach`` appends the current pose to the program
and writes it to disk (a file named after its content, in the context's
teach directory, :meth:`TeachFiles.record`); ``replay`` loads the file back
with :func:`robot.teach.load` -- validated against the arm -- and sends its
move positions as one joint-space goal (kind ``replay``:
:func:`robot.trajectory.lspb` legs through the points, or one blended plan).
``load (i,)`` loads the operator's file ``config.teach_files[i]`` (fixtures
written by :class:`TeachFiles`: a good program, a corrupt file, one for a
six-axis arm, one beyond the joint limits); a file that does not load is a
modelled outcome, ``teach file error: ...`` (the message of
:class:`robot.errors.TeachFileError`), and the current program is kept.

The ``File`` token is ``(name, positions)``: the file name (``""`` before
anything is taught or loaded) and the positions read from it (token units).

Ports
-----
=======  ======  =========  ===============================================
port     colour  direction  meaning
=======  ======  =========  ===============================================
Command  CMD     In         operator commands (takes ``teach``, ``replay``, ``load``)
Pose     POSE    I/O        the current commanded pose (read)
Params   SETUP   I/O        the host's settings (read: the planning settings of the replay)
Goal     GOAL    Out        the replay move for the planner
Result   RESULT  Out        ``(cid, "done")``, ``"empty teach file"``, ``"teach file error: ..."``
=======  ======  =========  ===============================================

>>> from models.controller.config import VERIFY
>>> from models.controller.context import RobotContext
>>> [t.name for t in module(VERIFY, RobotContext(VERIFY)).transitions]
['Record', 'Replay', 'Replay Empty', 'Load', 'Load Error']
>>> files = TeachFiles(RobotContext(VERIFY))
>>> name = files.record(((0.0, 10.0, 100.0, 0.0),))
>>> files.read(name)
((0.0, 10.0, 100.0, 0.0),)
>>> files.error("broken.json")
'teach file error: broken.json: not valid JSON at line 1 column 2: Expecting property name enclosed in double quotes'
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import tempfile
from typing import TYPE_CHECKING

import cpn
from cpn import var

from . import settings
from .colours import colour_sets
from .config import Config

if TYPE_CHECKING:
    from .context import RobotContext
    from robot.teach import TeachProgram

__all__ = ["module", "teach_program", "TeachFiles", "FIXTURES"]


def teach_program(ctx: RobotContext, file: tuple[tuple[float, ...], ...]) -> "TeachProgram":
    """The positions of a file token as a :class:`robot.teach.TeachProgram` (arm units: radians / mm).

    >>> from models.controller.config import VERIFY
    >>> from models.controller.context import RobotContext
    >>> ctx = RobotContext(VERIFY)
    >>> len(teach_program(ctx, ((0.0, 10.0, 100.0, 0.0),)).positions)
    1
    """
    from robot.teach import TeachProgram

    prog = TeachProgram(joints=ctx.arm.n, name="controller teach file", arm=ctx.arm.name)
    for q in file:
        prog = prog.move(ctx.to_model(q))
    return prog


def _good(ctx: RobotContext) -> str:
    """A good program: A and C of the taught points, a gripper close between them."""
    from robot.teach import TeachProgram

    qa = ctx.ik_point(0, ctx.config.home_q) or ctx.config.home_q
    qc = ctx.ik_point(2, qa) or qa
    prog = (TeachProgram(joints=ctx.arm.n, name="cycle", arm=ctx.arm.name)
            .move(ctx.to_model(qa)).gripper("close").move(ctx.to_model(qc)))
    return json.dumps(prog.to_dict(), indent=2)


def _other_arm(ctx: RobotContext) -> str:
    from robot.teach import TeachProgram

    n = 6 if ctx.arm.n != 6 else 4
    return json.dumps(TeachProgram(joints=n, name="other arm").move([0.0] * n).to_dict())


def _beyond_limits(ctx: RobotContext) -> str:
    from robot.teach import TeachProgram

    q = [float(hi) + 0.5 for _, hi in ctx.arm.qlim]
    return json.dumps(TeachProgram(joints=ctx.arm.n, name="beyond").move(q).to_dict())


#: The operator's teach files (``load (i,)`` loads ``config.teach_files[i]``): name -> content.
FIXTURES = {
    "cycle.json": _good,
    "broken.json": lambda ctx: "{not json",
    "other_arm.json": _other_arm,
    "beyond_limits.json": _beyond_limits,
}


class TeachFiles:
    """The teach files of one context: a temporary directory, memoised writes and reads."""

    def __init__(self, ctx: RobotContext) -> None:
        self.ctx = ctx
        self.directory = tempfile.mkdtemp(prefix="controller-teach-")
        for name in ctx.config.teach_files:
            with open(os.path.join(self.directory, name), "w", encoding="utf-8") as fh:
                fh.write(FIXTURES[name](ctx))
        self.record = functools.lru_cache(maxsize=None)(self._record)
        self._load = functools.lru_cache(maxsize=None)(self._load_uncached)

    def _record(self, positions: tuple[tuple[float, ...], ...]) -> str:
        """Write a program of ``positions`` with :func:`robot.teach.save`; its file name."""
        from robot.teach import save

        text = repr(positions).encode()
        name = "taught-" + hashlib.sha1(text).hexdigest()[:12] + ".json"
        save(teach_program(self.ctx, positions), os.path.join(self.directory, name), arm=self.ctx.arm)
        return name

    def _load_uncached(self, name: str) -> "tuple[tuple | None, str | None]":
        from robot.errors import TeachFileError
        from robot.teach import load

        try:
            prog = load(os.path.join(self.directory, name), arm=self.ctx.arm)
        except TeachFileError as e:
            return None, "teach file error: " + str(e).replace(self.directory + os.sep, "")
        return tuple(self.ctx.to_token(q) for q in prog.positions), None

    def read(self, name: str) -> tuple | None:
        """The move positions of file ``name`` (token units), ``None`` if it does not load."""
        return self._load(name)[0]

    def error(self, name: str) -> str | None:
        """Why file ``name`` does not load, or ``None``."""
        return self._load(name)[1]


def module(config: Config, ctx: RobotContext) -> cpn.Module:
    """The teach/replay module."""
    cs = colour_sets(config.timed)
    m = cpn.Module("Teach")
    command = m.place("Command", cs.CMD, port="in")
    pose = m.place("Pose", cs.POSE, port="io")
    params = m.place("Params", cs.SETUP, port="io")
    goal = m.place("Goal", cs.GOAL, port="out")
    result = m.place("Result", cs.RESULT, port="out")
    file = m.place("File", cs.FILE, init=[("", ())])
    c, a, q, f = var("c", cs.CID), var("a", cs.ARG), var("q", cs.POSE), var("f", cs.FILE)
    kd, s = var("kd", cs.KIND), var("s", cs.SETUP)
    files = ctx.teach_files()

    record = m.transition("Record", guard=lambda kd: kd == "teach")
    m.arc(command, record, (c, kd, a))
    m.arc(pose, record, q, both=True)
    m.arc(file, record, f)
    m.arc(record, file, lambda f, q: (files.record(f[1] + (q,)), f[1] + (q,)))
    m.arc(record, result, lambda c: (c, "done"))

    # the replay reads the file back from disk (robot.teach.load, validated against the arm)
    replay = m.transition("Replay", guard=lambda kd, f: kd == "replay" and f[0] != "")
    m.arc(command, replay, (c, kd, a))
    m.arc(pose, replay, q, both=True)
    m.arc(file, replay, f, both=True)
    m.arc(params, replay, s, both=True)
    m.arc(replay, goal, lambda c, q, a, f, s: (c, "replay", q, a, files.read(f[0]), settings.planning(s)))

    empty = m.transition("Replay Empty", guard=lambda kd, f: kd == "replay" and f[0] == "")
    m.arc(command, empty, (c, kd, a))
    m.arc(file, empty, f, both=True)
    m.arc(empty, result, lambda c: (c, "empty teach file"))

    def named(a: tuple) -> str:
        return config.teach_files[a[0]] if a and 0 <= a[0] < len(config.teach_files) else f"file {a}"

    load = m.transition("Load", guard=lambda kd, a: kd == "load" and files.error(named(a)) is None)
    m.arc(command, load, (c, kd, a))
    m.arc(file, load, f)
    m.arc(load, file, lambda a: (named(a), files.read(named(a))))
    m.arc(load, result, lambda c: (c, "done"))

    bad = m.transition("Load Error", guard=lambda kd, a: kd == "load" and files.error(named(a)) is not None)
    m.arc(command, bad, (c, kd, a))
    m.arc(bad, result, lambda c, a: (c, files.error(named(a))))
    return m
