"""Moved to :mod:`workbench.linear.crossings` (issue 21); this path is kept for one release."""

import sys

from workbench.linear import crossings as _moved

sys.modules[__name__] = _moved
