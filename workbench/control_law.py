"""Moved to :mod:`workbench.model.control_law` (issue 21); this path is kept for one release."""

import sys

from workbench.model import control_law as _moved

sys.modules[__name__] = _moved
