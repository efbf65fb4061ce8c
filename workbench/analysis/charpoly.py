"""Moved to :mod:`workbench.linear.charpoly` (issue 21); this path is kept for one release."""

import sys

from workbench.linear import charpoly as _moved

sys.modules[__name__] = _moved
