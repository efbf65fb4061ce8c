"""Model-free numerical kernels: Taylor jets, real roots and bisection, polynomial and
Hurwitz algebra, collocation and continuation of periodic orbits, ensemble integration.

Nothing here knows about submarines: every function takes arrays and callables.
"""
