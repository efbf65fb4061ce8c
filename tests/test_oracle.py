"""Issue 20 item 1: stable intervals against an independent oracle over the whole input box.

Hypothesis draws a design anywhere a design file may go (either preset, U0 0.1-25 m/s,
z_GB up to L/2, alpha 0-1, T_C' 0.01-10^4 log-uniform, every controller type, any map
window inside (0, 10]), and the claimed stable ranges of ``find_crossings`` are checked
at speeds across the window, clustered toward each claimed end, by the exact
Routh-Hurwitz test on the float closed-loop matrix (``tests/exact.py``: rational
arithmetic, no rounding, sharing no code with the core).  A point inside a claimed range
must be stable, a point outside it unstable; only points within 1e-7 (relative) of a
claimed end, where the float matrix's own rounding decides, are skipped.
"""

from __future__ import annotations

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, assume, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from workbench import InputError, closed_loop_matrix, design_gains, find_crossings, load_design
from workbench.model.dynamics import reduced_model

from conftest import examples  # noqa: E402
from exact import matrix_is_hurwitz  # noqa: E402

EXAMPLES = 15  # per controller type


@st.composite
def designs(draw, ctl: str):
    vehicle = draw(st.sampled_from(["suboff", "npsauv"]))
    L = 4.356 if vehicle == "suboff" else 5.3
    U0 = draw(st.floats(0.1, 25.0))
    z_GB = 10 ** draw(st.floats(-3.0, np.log10(L / 2)))
    alpha = draw(st.floats(0.0, 1.0))
    T_C = 10 ** draw(st.floats(-2.0, 4.0))
    lo = 10 ** draw(st.floats(-2.5, -0.05))
    hi = draw(st.floats(1.05, 10.0))
    sets = [f"vehicle={vehicle}", f"U0={U0!r}", f"z_GB={z_GB!r}", f"alpha={alpha!r}", f"T_C={T_C!r}",
            f"map.u_ratio=[{lo!r}, {hi!r}]"]
    if ctl in ("integral", "lqr"):
        sets.append(f'controller.type="{ctl}"')
    try:
        d = load_design(None, sets)
        if ctl == "explicit":  # a pole placement's gains, each scaled by 0.5-2
            K = design_gains(d) * np.array(draw(st.lists(st.floats(0.5, 2.0), min_size=4, max_size=4)))
            d = load_design(None, sets + [f"controller.K=[{', '.join(repr(float(k)) for k in K)}]"])
        design_gains(d)
    except InputError:  # uncontrollable, or a vehicle that the design cannot hold
        assume(False)
    return d


def check_against_oracle(d):
    cs = find_crossings(d)  # its claimed ranges are checked whatever its verdict at U0
    m, K = reduced_model(d), np.array(cs.K)
    lo, hi = d.u_ratio_range
    ranges = [(a, b) for a, b in cs.stable_ranges]
    ends = sorted({e for r in ranges for e in r} | {lo, hi})
    pts = list(np.geomspace(lo, hi, 24)[1:-1]) + [1.0]
    for a, b in zip(ends[:-1], ends[1:], strict=True):  # each piece, clustered toward its ends
        x = np.cos(np.linspace(0, np.pi, 7))[1:-1]
        pts += list(0.5 * (a + b) + 0.5 * (b - a) * x)
    for u in pts:
        if any(abs(u - e) <= 1e-7 * max(u, 1.0) for e in ends):
            continue
        claimed = any(a < u < b for a, b in ranges)
        if u == 1.0 and cs.stability.status == "not_resolved":
            reason = cs.stability.reason
            if reason.startswith("stability at U0 cannot be decided"):
                continue  # said so: an eigenvalue within rounding of the axis
            # "stable at U0, but only on a range narrower than double precision"
            claimed = claimed or reason.startswith("stable at U0")
        assert matrix_is_hurwitz(closed_loop_matrix(m, K, u * d.U0)) == claimed, (
            d.to_dict(), u, claimed, ranges, [(c.u_ratio, c.kind) for c in cs.crossings])
    return cs.stability.status


@pytest.mark.parametrize("ctl", ["pole_placement", "integral", "lqr", "explicit"])
def test_stable_ranges_agree_with_exact_hurwitz_over_the_input_box(ctl):
    @settings(max_examples=examples(EXAMPLES), deadline=None, derandomize=True, database=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
    @given(d=designs(ctl))
    def run(d):
        assert d.controller_type == ctl
        check_against_oracle(d)

    run()
