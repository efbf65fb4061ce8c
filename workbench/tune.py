"""Moved to :mod:`workbench.presentation.tune` (issue 21); this path is kept for one release."""

import sys

from workbench.presentation import tune as _moved

sys.modules[__name__] = _moved
