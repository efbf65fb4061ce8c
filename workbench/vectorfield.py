"""Moved to :mod:`workbench.model.vectorfield` (issue 21); this path is kept for one release."""

import sys

from workbench.model import vectorfield as _moved

sys.modules[__name__] = _moved
