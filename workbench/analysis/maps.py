"""Moved (issue 21): the linear map is :mod:`workbench.linear.maps`, the map with its l1
and codimension-2 points :mod:`workbench.bifurcation.maps`; this path is kept for one release."""

from workbench.bifurcation.maps import bifurcation_map, map_family  # noqa: F401
from workbench.linear.maps import *  # noqa: F403
from workbench.linear.maps import __all__ as _linear_all

__all__ = [*_linear_all, "bifurcation_map", "map_family"]
