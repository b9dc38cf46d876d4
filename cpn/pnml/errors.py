"""The one exception of the PNML reader and writer.

>>> from cpn.pnml.errors import PNMLError
>>> issubclass(PNMLError, ValueError)
True
"""

from __future__ import annotations

from ..errors import CPNError

__all__ = ["PNMLError"]


class PNMLError(CPNError, ValueError):
    """Malformed or unsupported PNML, or a net that PNML cannot express.

    The message names the PNML element (its tag and ``id``) and what was
    expected there.
    """
