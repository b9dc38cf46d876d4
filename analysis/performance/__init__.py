"""Performance statistics over independent simulation replications.

* :mod:`.replications` -- running replications with independent seeds,
  confidence intervals (Student's t) and the performance report as data;
* :mod:`.render` -- that report as text, CSV, JSON or HTML, and monitor plots.
"""

from .replications import *  # noqa: F403
from .replications import __all__ as _replications

__all__ = list(_replications)
