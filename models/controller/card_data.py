"""The PMAC card's own limits, restated as data: soft limits and revolute joints per arm,
and the bounds of the variables the host may set.  Read by the card's model
(:mod:`.pmac`) and by its interrupt cycle (:mod:`.cardcycle`)."""

from __future__ import annotations

__all__ = ["CARD_LIMITS", "CARD_ARMS", "CARD_BOUNDS"]

#: The card's soft limits (PMAC Ixx13 / Ixx14), restated from the reference's
#: joint ranges of the SCARA, in token units (deg, deg, mm, deg).
CARD_LIMITS: tuple[tuple[float, float], ...] = ((-50.0, 50.0), (-88.0, 88.0), (0.0, 210.0), (-360.0, 360.0))

#: Which joints are revolute (their values are degrees on the card).
_REVOLUTE = (True, True, False, True)

#: The card's soft limits and revolute joints per arm (``Config.arm``), restated from the
#: reference's joint ranges (the HP6's in this model's joint zero, ``robot.arms.hp6()``).
CARD_ARMS: dict[str, tuple[tuple[tuple[float, float], ...], tuple[bool, ...]]] = {
    "scara": (CARD_LIMITS, _REVOLUTE),
    "hp6": (((-170.0, 170.0), (-180.0, 65.0), (-175.0, 250.0), (-180.0, 180.0), (-225.0, 45.0),
             (-360.0, 360.0)), (True,) * 6),
}

#: The card's own bounds of the variables the host may set (restated, not the
#: host's validation): item -> (lo, hi).  Motor items ``Ixx16`` (max program
#: velocity, counts/ms = deg/s at 1000 counts/deg) and ``Ixx17`` (max program
#: acceleration, counts/ms^2); ``P101`` tool length, ``P111..113`` user frame (mm).
CARD_BOUNDS: dict[str, tuple[float, float]] = {
    "I16": (0.0, 180.0), "I17": (0.0, 1.0), "P101": (0.0, 150.0),
    "P111": (-100.0, 100.0), "P112": (-100.0, 100.0), "P113": (-100.0, 100.0),
    "%": (1.0, 100.0),
}
