"""Small statistics of sampled answers: the interval a share of draws pins down."""

from __future__ import annotations

import math

__all__ = ["wilson_interval", "standard_error"]


def wilson_interval(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval of a binomial share (95 % with the default ``z``).

    Parameters
    ----------
    k : int
        Successes (e.g. draws found stable).
    n : int
        Draws (> 0).
    z : float
        Standard normal quantile of the interval (1.96: 95 %).

    Returns
    -------
    (float, float)
        The interval's ends, shares 0-1.
    """
    if n <= 0 or not 0 <= k <= n:
        raise ValueError(f"need 0 <= k <= n and n > 0, got k={k}, n={n}")
    p = k / n
    c = (p + z * z / (2 * n)) / (1 + z * z / n)
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, c - h), min(1.0, c + h)


def standard_error(k: int, n: int) -> float:
    """The standard error sqrt(p (1 - p) / n) of the share p = k / n (0-1).

    Parameters
    ----------
    k : int
        Successes.
    n : int
        Draws (> 0).

    Returns
    -------
    float
    """
    if n <= 0 or not 0 <= k <= n:
        raise ValueError(f"need 0 <= k <= n and n > 0, got k={k}, n={n}")
    p = k / n
    return math.sqrt(p * (1 - p) / n)
