"""Moved to :mod:`workbench.paper.verification` (issue 21); this path is kept for one release."""

import sys

from workbench.paper import verification as _moved

sys.modules[__name__] = _moved
