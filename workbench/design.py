"""Moved to :mod:`workbench.model.design` (issue 21); this path is kept for one release."""

import sys

from workbench.model import design as _moved

sys.modules[__name__] = _moved
