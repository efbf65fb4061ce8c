"""Moved to :mod:`workbench.linear.stability` (issue 21); this path is kept for one release."""

import sys

from workbench.linear import stability as _moved

sys.modules[__name__] = _moved
