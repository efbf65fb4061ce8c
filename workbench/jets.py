"""Moved to :mod:`workbench.numerics.jets` (issue 21); this path is kept for one release."""

import sys

from workbench.numerics import jets as _moved

sys.modules[__name__] = _moved
