"""The properties the controller must have, as CTL formula texts.

Plain strings in the grammar of ``docs/ctl.md`` (checked by
:func:`analysis.ctl.check` in the tests, or ``cpn report ... --prop``); the
model package does not import ``analysis``.

=============  ============================================================
name           meaning
=============  ============================================================
terminal       every dead marking is the designated terminal one (the HMI
               has finished its script)
finishes       on every path the HMI finishes (inevitability)
safe           no unsafe segment ever reaches the PMAC buffer
buffer         the PMAC buffer never holds more than its size
acknowledged   every pending host request is eventually answered
answered       every operator command eventually gets a result
=============  ============================================================

>>> properties(2)["buffer"]
'AG tokens("PMAC\\'Buffer 1") <= 2'
"""

from __future__ import annotations

__all__ = ["properties", "FINISHED", "UNSAFE", "BUFFER", "PENDING"]

FINISHED = "HMI'Finished 1"
UNSAFE = "PMAC'Unsafe 1"
BUFFER = "PMAC'Buffer 1"
PENDING = "Communication'Pending 1"


def properties(buffer_size: int = 2) -> dict[str, str]:
    """The named CTL properties for a buffer of ``buffer_size`` segments."""
    return {
        "terminal": f'AG (dead -> marked("{FINISHED}"))',
        "finishes": f'AF marked("{FINISHED}")',
        "safe": f'AG not marked("{UNSAFE}")',
        "buffer": f'AG tokens("{BUFFER}") <= {buffer_size}',
        "acknowledged": f'AG (marked("{PENDING}") -> AF marked("Top\'Host Response 1"))',
        "answered": 'AG (marked("Top\'Operator Cmd 1") -> AF marked("Top\'Cmd Result 1"))',
    }
