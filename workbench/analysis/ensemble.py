"""Moved to :mod:`workbench.numerics.ensemble` (issue 21); this path is kept for one release."""

import sys

from workbench.numerics import ensemble as _moved

sys.modules[__name__] = _moved
