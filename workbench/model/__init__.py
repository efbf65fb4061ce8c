"""The vehicle and its autopilot as equations: vehicles, designs, the reduced model
(eqns 6-8, 13), the linear plant, the control laws and the nonlinear closed loop.
"""
