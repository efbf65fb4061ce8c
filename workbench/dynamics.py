"""Moved to :mod:`workbench.model.dynamics` (issue 21); this path is kept for one release."""

import sys

from workbench.model import dynamics as _moved

sys.modules[__name__] = _moved
