"""Moved to :mod:`workbench.numerics.roots` (issue 21); this path is kept for one release."""

import sys

from workbench.numerics import roots as _moved

sys.modules[__name__] = _moved
