"""Nonlinear local analysis: normal forms at the crossings (l1, pitchfork a3), the
codimension-2 points, and limit-cycle branches by collocation continuation.
"""
