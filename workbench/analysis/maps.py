"""Moved to :mod:`workbench.linear.maps` (issue 21); this path is kept for one release."""

import sys

from workbench.linear import maps as _moved

sys.modules[__name__] = _moved
