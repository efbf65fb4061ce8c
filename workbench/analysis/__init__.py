"""Linear analysis of the closed loop along the speed U: eigenvalues, crossings, maps."""
