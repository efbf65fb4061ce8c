"""Moved to :mod:`workbench.bifurcation.cycles` (issue 21); this path is kept for one release."""

import sys

from workbench.bifurcation import cycles as _moved

sys.modules[__name__] = _moved
