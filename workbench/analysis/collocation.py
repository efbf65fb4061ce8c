"""Moved to :mod:`workbench.numerics.collocation` (issue 21); this path is kept for one release."""

import sys

from workbench.numerics import collocation as _moved

sys.modules[__name__] = _moved
