"""Denavit-Hartenberg tables: :class:`Link`, the conventions, and each link's constant matrices.

The data half of :mod:`robot.kinematics` (which re-exports :class:`Link` and
:data:`CONVENTIONS`): a link is a frozen value, checked when made, and
:func:`link_parts` splits its transform around the joint screw for the
chosen convention (read :mod:`robot.kinematics` for the conventions).

>>> L, R = link_parts(Link(1.0, 0.0), "standard")
>>> R[:3, 3].tolist()
[1.0, 0.0, 0.0]
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from .errors import ArgumentError, ArgumentTypeError

__all__ = ["CONVENTIONS", "Convention", "Link", "link_parts"]

FloatArray = NDArray[np.float64]
#: the name of a D-H convention: standard (Denavit-Hartenberg), modified (Craig), modified with a beta twist (Hayati)
Convention = Literal["standard", "modified", "mdh-beta"]
#: the D-H conventions a link may use
CONVENTIONS: tuple[str, ...] = ("standard", "modified", "mdh-beta")


@dataclass(frozen=True)
class Link:
    """One link of a serial arm, in D-H parameters.

    Parameters
    ----------
    a, alpha : float
        Link length and twist (radians).  For the modified convention they are
        ``a_{i-1}``, ``alpha_{i-1}``.
    d : float
        Link offset of a revolute joint.  Must be 0 for a prismatic joint,
        whose ``d`` is ``q + offset``.
    offset : float
        Added to the joint variable: ``theta = q + offset`` (revolute) or
        ``d = q + offset`` (prismatic).
    kind : {"R", "P"}
        Revolute or prismatic.
    qlim : (float, float)
        Joint range ``(lo, hi)`` in radians or length units.
    beta : float
        Rotation about y after ``Rx(alpha)`` (``"mdh-beta"`` convention only).
    theta : float
        Constant joint angle of a prismatic link (0 for revolute ones).
    name : str
        Axis name used in messages, e.g. ``"S"``; default ``"joint i"``.

    Examples
    --------
    >>> Link(325.0, 0.0, 387.0, qlim=(-1, 1)).replace(a=326.0).a
    326.0
    >>> Link(0.0, 0.0, 5.0, kind="P")
    Traceback (most recent call last):
    ...
    robot.errors.ArgumentError: prismatic link has d = 5.0; its d is q + offset, put constant parts in offset
    """

    a: float
    alpha: float
    d: float = 0.0
    offset: float = 0.0
    kind: Literal["R", "P"] = "R"
    qlim: tuple[float, float] = (-math.inf, math.inf)
    beta: float = 0.0
    theta: float = 0.0
    name: str = ""

    def __post_init__(self) -> None:
        for field in ("a", "alpha", "d", "offset", "beta", "theta"):
            value = getattr(self, field)
            try:
                fval = float(value)
            except (TypeError, ValueError) as exc:
                raise ArgumentTypeError(f"Link.{field} must be a number, got {type(value).__name__} {value!r}") from exc
            if not math.isfinite(fval):
                raise ArgumentError(f"Link.{field} must be finite, got {fval}")
            object.__setattr__(self, field, fval)
        if self.kind not in ("R", "P"):
            raise ArgumentError(f"Link.kind must be 'R' or 'P', got {self.kind!r}")
        try:
            lo, hi = (float(v) for v in self.qlim)
        except (TypeError, ValueError) as exc:
            raise ArgumentTypeError(f"Link.qlim must be a pair (lo, hi), got {self.qlim!r}") from exc
        if not lo <= hi:
            raise ArgumentError(f"Link.qlim = ({lo}, {hi}) must have lo <= hi")
        object.__setattr__(self, "qlim", (lo, hi))
        if self.kind == "P" and self.d != 0.0:
            raise ArgumentError(
                f"prismatic link has d = {self.d}; its d is q + offset, put constant parts in offset"
            )
        if self.kind == "R" and self.theta != 0.0:
            raise ArgumentError(f"revolute link has theta = {self.theta}; its theta is q + offset, use offset")

    @property
    def revolute(self) -> bool:
        """True for a revolute joint."""
        return self.kind == "R"

    def replace(self, **changes: Any) -> Link:
        """A copy with some fields changed (like ``attrs.evolve``)."""
        return dataclasses.replace(self, **changes)


def _snap(x: float) -> float:
    """Round cos/sin of table angles such as 90 or 180 degrees to exact 0, +-1."""
    for v in (0.0, 1.0, -1.0):
        if abs(x - v) < 1e-15:
            return v
    return x


def _rx(alpha: float) -> FloatArray:
    c, s = _snap(math.cos(alpha)), _snap(math.sin(alpha))
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def _ry(beta: float) -> FloatArray:
    c, s = _snap(math.cos(beta)), _snap(math.sin(beta))
    return np.array([[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1.0]])


def _tx(a: float) -> FloatArray:
    T = np.eye(4)
    T[0, 3] = a
    return T


def link_parts(link: Link, convention: str) -> tuple[FloatArray, FloatArray]:
    """Constant matrices ``L, R`` with ``A = L @ Rz(theta) Tz(d) @ R`` for ``link`` in ``convention``."""
    if convention == "modified":
        return _rx(link.alpha) @ _tx(link.a), np.eye(4)
    right = _tx(link.a) @ _rx(link.alpha)
    if convention == "mdh-beta":
        right = right @ _ry(link.beta)
    return np.eye(4), right
