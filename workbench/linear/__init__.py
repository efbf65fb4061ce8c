"""The linearised closed loop along the speed U: its characteristic polynomial, the direct
stability test, the exact crossings, eigenvalues, bifurcation maps, margins, trim and
the tuner's readout.  Nothing here is nonlinear beyond the model's equilibria.

For one release this package also answers for the old module ``workbench.linear`` (now
:mod:`workbench.model.plant`): its names are re-exported here.
"""

from workbench.model.plant import *  # noqa: F403  (the old module workbench.linear)
from workbench.model.plant import __all__ as _plant_all

__all__ = list(_plant_all)
