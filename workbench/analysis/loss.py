"""Moved to :mod:`workbench.timedomain.loss` (issue 21); this path is kept for one release."""

import sys

from workbench.timedomain import loss as _moved

sys.modules[__name__] = _moved
