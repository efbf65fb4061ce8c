"""Controller synthesis: LMI search and direct search for a larger stable speed range.

This is the only package that imports cvxpy (lazily, inside functions).
"""
