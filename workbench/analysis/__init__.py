"""Moved: the modules of ``workbench.analysis`` now live in the rooms ``numerics``, ``linear``,
``bifurcation``, ``timedomain`` and ``paper`` (issue 21); these paths are kept for one release."""
