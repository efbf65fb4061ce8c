"""Moved to :mod:`workbench.paper.studies` (issue 21); this path is kept for one release."""

import sys

from workbench.paper import studies as _moved

sys.modules[__name__] = _moved
