"""Moved to :mod:`workbench.model.vehicles._toml` (issue 21); this path is kept for one release."""

import sys

from workbench.model.vehicles import _toml as _moved

sys.modules[__name__] = _moved
