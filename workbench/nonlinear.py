"""Moved to :mod:`workbench.model.nonlinear` (issue 21); this path is kept for one release."""

import sys

from workbench.model import nonlinear as _moved

sys.modules[__name__] = _moved
