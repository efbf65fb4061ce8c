"""Time-domain answers: simulation of the nonlinear closed loop, the disturbance a boat
survives (tolerance ensembles) and the loss-of-control study of a map.
"""
