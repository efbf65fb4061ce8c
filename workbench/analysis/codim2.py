"""Moved to :mod:`workbench.bifurcation.codim2` (issue 21); this path is kept for one release."""

import sys

from workbench.bifurcation import codim2 as _moved

sys.modules[__name__] = _moved
