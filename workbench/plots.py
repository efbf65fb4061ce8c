"""Moved to :mod:`workbench.presentation.plots` (issue 21); this path is kept for one release."""

import sys

from workbench.presentation import plots as _moved

sys.modules[__name__] = _moved
