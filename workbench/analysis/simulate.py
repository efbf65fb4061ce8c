"""Moved to :mod:`workbench.timedomain.simulate` (issue 21); this path is kept for one release."""

import sys

from workbench.timedomain import simulate as _moved

sys.modules[__name__] = _moved
