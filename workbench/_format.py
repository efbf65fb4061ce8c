"""Number formatting shared by every text() and page: printed digits must not depend
on the last bits of a floating-point result (issue 13: reports byte-identical across
BLAS kernels)."""

from __future__ import annotations


def fixed(x: float, decimals: int = 4, sign: bool = False) -> str:
    """``x`` to ``decimals`` places, with no "-0.0000" for a value that rounds to zero."""
    r = round(float(x), decimals)
    if r == 0:
        r = 0.0  # also turns -0.0 into 0.0
    return f"{r:+.{decimals}f}" if sign else f"{r:.{decimals}f}"


def complex_text(z: complex, decimals: int = 4, sign: bool = False) -> str:
    """``a+bj`` to ``decimals`` places; an imaginary part that rounds to zero prints "+0.0000j"."""
    return f"{fixed(z.real, decimals, sign)}{fixed(z.imag, decimals, True)}j"


#: A real part below this (1/s: a time constant of 300 years) is printed as zero: it is
#: rounding (a structurally zero eigenvalue comes out as 1e-17 or so), not a mode.
NEGLIGIBLE_RATE = 1e-10


def _real_part_text(x: float, decimals: int) -> str:
    """``x`` to ``decimals`` places, or to three significant digits where it would round
    to zero but is not negligible: the slow depth mode of a slow controller (-5.5e-06 1/s)
    must not print as a neutral "0.0000"."""
    if round(float(x), decimals) == 0 and abs(x) >= NEGLIGIBLE_RATE:
        return f"{float(x):.2e}"
    return fixed(x, decimals)


def eigenvalue_text(z: complex, decimals: int = 4) -> str:
    """A real eigenvalue as "-0.4936" (a small one as "-5.51e-06", its sign and size
    kept), one of a conjugate pair as "-0.0206 +- 0.2409j"."""
    z = complex(z)
    if round(abs(z.imag), decimals) == 0:
        return _real_part_text(z.real, decimals)
    return f"{_real_part_text(z.real, decimals)} +- {fixed(abs(z.imag), decimals)}j"


def eigenvalues_text(evs, decimals: int = 4) -> str:
    """Eigenvalues, one of each conjugate pair (the one with Im >= 0), by real part."""
    evs = sorted((complex(e) for e in evs if complex(e).imag >= 0), key=lambda e: (e.real, e.imag))
    return ", ".join(eigenvalue_text(e, decimals) for e in evs)


def strict_json(v):
    """``v`` made strict JSON: non-finite floats become None, numpy arrays and scalars
    Python lists and numbers, tuples lists and dictionary keys strings."""
    import math
    import numbers

    if isinstance(v, dict):
        return {str(k): strict_json(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [strict_json(x) for x in v]
    if v is None or isinstance(v, (bool, str)):
        return v
    if hasattr(v, "tolist"):  # numpy arrays and scalars
        return strict_json(v.tolist())
    if isinstance(v, numbers.Integral):
        return int(v)
    if isinstance(v, numbers.Real):
        f = float(v)
        return f if math.isfinite(f) else None
    return v
