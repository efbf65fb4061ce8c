"""Moved to :mod:`workbench.timedomain.tolerance` (issue 21); this path is kept for one release."""

import sys

from workbench.timedomain import tolerance as _moved

sys.modules[__name__] = _moved
