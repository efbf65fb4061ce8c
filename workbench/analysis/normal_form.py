"""Moved to :mod:`workbench.bifurcation.normal_form` (issue 21); this path is kept for one release."""

import sys

from workbench.bifurcation import normal_form as _moved

sys.modules[__name__] = _moved
