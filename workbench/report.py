"""Moved to :mod:`workbench.presentation.report` (issue 21); this path is kept for one release."""

import sys

from workbench.presentation import report as _moved

sys.modules[__name__] = _moved
