"""Moved to :mod:`workbench.presentation.cli` (issue 21); this path is kept for one release."""

import sys

from workbench.presentation import cli as _moved

sys.modules[__name__] = _moved
