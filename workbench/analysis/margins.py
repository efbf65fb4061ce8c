"""Moved to :mod:`workbench.linear.margins` (issue 21); this path is kept for one release."""

import sys

from workbench.linear import margins as _moved

sys.modules[__name__] = _moved
