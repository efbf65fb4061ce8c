"""Moved to :mod:`workbench.linear.eigen` (issue 21); this path is kept for one release."""

import sys

from workbench.linear import eigen as _moved

sys.modules[__name__] = _moved
