"""Moved to :mod:`workbench.linear.readout` (issue 21); this path is kept for one release."""

import sys

from workbench.linear import readout as _moved

sys.modules[__name__] = _moved
