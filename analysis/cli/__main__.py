"""``python -m analysis.cli ...``: the ``cpn`` command."""

import sys

from .main import main

sys.exit(main())
