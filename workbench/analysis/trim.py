"""Moved to :mod:`workbench.linear.trim` (issue 21); this path is kept for one release."""

import sys

from workbench.linear import trim as _moved

sys.modules[__name__] = _moved
