"""The arms of ``shared/reference/robot.md`` as :class:`~robot.kinematics.SerialArm` objects.

All four use the *standard* D-H convention of the tables; the tables' degrees
are converted to radians, and lengths keep the tables' units: millimetres for
the SCARA, HP6 and MH12, metres for the Puma 560.

HP6 mastering pose
------------------
The HP6 table is used exactly as given (no joint offsets, ``d_R = -635``,
``d_T = -95``).  At the mastering pose ``q0 = (0, -90, 0, 0, -90, 0)`` degrees it
puts the flange centre at ``(785, 0, 630)`` mm with the tool z-axis pointing
straight down (``R = diag(1, -1, -1)``), which is what the reference states;
no offset or sign change was needed.  Note what this implies: joint zero of
this *model* is not the controller's pulse zero -- at ``q = 0`` the lower arm
points down (frame 2 at ``(150, 0, -570)``) and the tool centre is at
``(875, 0, -730)``.  A controller whose mastering pose reads all zeros differs
from this model by ``-90`` degrees on L and B; convert at that interface rather
than here, so the paper's numbers and the table stay comparable.

The joint ranges are those of the tables.  Where the reference gives none
(MH12, Puma 560) the values are typical published ones and are marked as such
below; check them against the robot's datasheet before relying on them.

>>> import numpy as np
>>> arm = hp6()
>>> T = arm.fkine(np.radians([0, -90, 0, 0, -90, 0]))
>>> np.round(T, 9) + 0.0
array([[  1.,   0.,   0., 785.],
       [  0.,  -1.,   0.,   0.],
       [  0.,   0.,  -1., 630.],
       [  0.,   0.,   0.,   1.]])
"""

from __future__ import annotations

import math
from typing import Literal, Sequence

import numpy as np
from numpy.typing import ArrayLike

from .kinematics import Link, SerialArm

__all__ = ["scara", "hp6", "mh12", "puma560", "HP6_MASTERING_DEG"]

#: The HP6 mastering pose of the reference, in degrees.
HP6_MASTERING_DEG: tuple[float, ...] = (0.0, -90.0, 0.0, 0.0, -90.0, 0.0)


def _deg_range(lo: float, hi: float) -> tuple[float, float]:
    return (math.radians(lo), math.radians(hi))


def _dh_arm(
    name: str,
    a: Sequence[float],
    alpha_deg: Sequence[float],
    d: Sequence[float],
    ranges_deg: Sequence[tuple[float, float]],
    names: Sequence[str],
    offset_deg: Sequence[float] | None = None,
    base: ArrayLike | None = None,
    tool: ArrayLike | None = None,
) -> SerialArm:
    offs = offset_deg if offset_deg is not None else [0.0] * len(a)
    links = [
        Link(
            a=float(a[i]),
            alpha=math.radians(alpha_deg[i]),
            d=float(d[i]),
            offset=math.radians(offs[i]),
            qlim=_deg_range(*ranges_deg[i]),
            name=names[i],
        )
        for i in range(len(a))
    ]
    return SerialArm(name, links, "standard", base=base, tool=tool)


def scara(
    ranges: Literal["model", "datasheet"] = "model",
    base: ArrayLike | None = None,
    tool: ArrayLike | None = None,
) -> SerialArm:
    """Four-axis SCARA of the Adept Cobra 600 class (mm), joints ``theta1, theta2, d3, theta4``.

    Parameters
    ----------
    ranges : {"model", "datasheet"}
        ``"model"``: the reference's +-50 deg, +-88 deg, 0..210 mm, +-360 deg;
        ``"datasheet"``: about +-105 deg, +-150 deg, 0..210 mm, +-360 deg.

    Notes
    -----
    With link 2 twisted by 180 deg the tool z-axis points down, the height is
    ``z = d1 - d3 = 387 - q3`` and the tool yaw is ``phi = theta1 + theta2 - theta4``.

    Examples
    --------
    >>> T = scara().fkine([0.0, 0.0, 100.0, 0.0])
    >>> np.round(T[:3, 3], 9).tolist()
    [600.0, 0.0, 287.0]
    """
    if ranges == "model":
        r1, r2 = (-50.0, 50.0), (-88.0, 88.0)
    elif ranges == "datasheet":
        r1, r2 = (-105.0, 105.0), (-150.0, 150.0)
    else:
        raise ValueError(f"ranges must be 'model' or 'datasheet', got {ranges!r}")
    links = [
        Link(325.0, 0.0, 387.0, qlim=_deg_range(*r1), name="theta1"),
        Link(275.0, math.pi, 0.0, qlim=_deg_range(*r2), name="theta2"),
        Link(0.0, 0.0, kind="P", qlim=(0.0, 210.0), name="d3"),
        Link(0.0, 0.0, 0.0, qlim=_deg_range(-360.0, 360.0), name="theta4"),
    ]
    return SerialArm("scara", links, "standard", base=base, tool=tool)


def hp6(base: ArrayLike | None = None, tool: ArrayLike | None = None) -> SerialArm:
    """Yaskawa Motoman HP6 (mm), axes S, L, U, R, B, T; base frame at L-axis height.

    The table of the reference as given; see the module docstring for the
    mastering pose ``HP6_MASTERING_DEG``.

    >>> hp6().n, [link.name for link in hp6().links]
    (6, ['S', 'L', 'U', 'R', 'B', 'T'])
    """
    return _dh_arm(
        "hp6",
        a=(150.0, 570.0, 155.0, 0.0, 0.0, 0.0),
        alpha_deg=(-90.0, -180.0, -90.0, 90.0, -90.0, 180.0),
        d=(0.0, 0.0, 0.0, -635.0, 0.0, -95.0),
        ranges_deg=((-170, 170), (-90, 155), (-175, 250), (-180, 180), (-45, 225), (-360, 360)),
        names=("S", "L", "U", "R", "B", "T"),
        base=base,
        tool=tool,
    )


def mh12(base: ArrayLike | None = None, tool: ArrayLike | None = None) -> SerialArm:
    """Yaskawa Motoman MH12 (mm), base on the floor, ``theta2`` offset -90 deg.

    The D-H table is the reference's.  Its joint ranges are **not** in the
    reference: the values used (S +-170, L -90..155, U -175..240, R +-200,
    B +-135, T +-360 deg) are approximate published figures.  At ``q = 0`` the
    lower arm stands vertical and the forearm points forward along x.

    >>> np.round(mh12().fkine(np.zeros(6))[:3, 3], 9).tolist()
    [895.0, 0.0, 1264.0]
    """
    return _dh_arm(
        "mh12",
        a=(155.0, 614.0, 200.0, 0.0, 0.0, 0.0),
        alpha_deg=(-90.0, 0.0, -90.0, 90.0, -90.0, 0.0),
        d=(450.0, 0.0, 0.0, 640.0, 0.0, 100.0),
        offset_deg=(0.0, -90.0, 0.0, 0.0, 0.0, 0.0),
        ranges_deg=((-170, 170), (-90, 155), (-175, 240), (-200, 200), (-135, 135), (-360, 360)),
        names=("S", "L", "U", "R", "B", "T"),
        base=base,
        tool=tool,
    )


def puma560(base: ArrayLike | None = None, tool: ArrayLike | None = None) -> SerialArm:
    """The Puma 560 (metres), standard D-H as in the reference (``d1 = 0.6718``).

    Joint ranges are not in the reference; the values used are those of the
    Robotics Toolbox model (+-160, +-110, +-135, +-266, +-100, +-266 deg).

    >>> np.round(puma560().fkine(np.zeros(6))[:3, 3], 9).tolist()
    [0.4521, -0.15, 1.1036]
    """
    return _dh_arm(
        "puma560",
        a=(0.0, 0.4318, 0.0203, 0.0, 0.0, 0.0),
        alpha_deg=(90.0, 0.0, -90.0, 90.0, -90.0, 0.0),
        d=(0.6718, 0.0, 0.15, 0.4318, 0.0, 0.0),
        ranges_deg=((-160, 160), (-110, 110), (-135, 135), (-266, 266), (-100, 100), (-266, 266)),
        names=("waist", "shoulder", "elbow", "wrist1", "wrist2", "wrist3"),
        base=base,
        tool=tool,
    )
