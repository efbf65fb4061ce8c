"""Stable intervals checked against an exact rational Routh-Hurwitz test (issue 8).

Every reported interval is tested at many points inside and just outside it with
exact arithmetic on the closed-loop matrix (tests/exact.py); so is every "unstable at
U0" verdict.  Designs span log-uniform T_C' in [0.05, 5000] (slow controllers, where c0
is tiny and crossings degenerate), random z_GB, alpha and U0, and random explicit gains
around the pole placement (many of them unstable at U0).  Zero wrong answers allowed:
a design may be reported "not resolved", never wrongly stable.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from workbench.bifurcation.maps import bifurcation_map
from workbench.linear.crossings import find_crossings
from workbench.model.control_law import CONTROLLABILITY_LIMIT, controllability_condition, design_gains
from workbench.model.controllers import Explicit
from workbench.model.design import load_design
from workbench.model.dynamics import reduced_model
from workbench.model.plant import closed_loop_matrix

from exact import matrix_is_hurwitz


def _exactly_stable(model, K, design, u) -> bool:
    return matrix_is_hurwitz(closed_loop_matrix(model, K, u * design.U0))


def _random_cases(n: int, seed: int):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        T_C = float(np.exp(rng.uniform(np.log(0.05), np.log(5000.0))))
        d = load_design(None, [
            f"vehicle={'suboff' if rng.random() < 0.6 else 'npsauv'}",
            f"U0={rng.uniform(0.5, 5.0)!r}", f"z_GB={rng.uniform(0.01, 0.2)!r}",
            f"alpha={rng.uniform(0.0, 1.0)!r}", f"T_C={T_C!r}"])
        if controllability_condition(reduced_model(d)) > CONTROLLABILITY_LIMIT / 1e3:
            continue
        if rng.random() < 0.35:  # explicit gains: the placement, perturbed (often unstable)
            K = design_gains(d) * np.exp(rng.normal(0.0, 0.6, 4)) * np.where(rng.random(4) < 0.1, -1, 1)
            d = dataclasses.replace(d, controller=Explicit(K=tuple(float(k) for k in K)))
        out.append(d)
    return out


CASES = _random_cases(160, seed=8)


def _check(design, cs) -> int:
    """Number of points where the report disagrees with the exact test."""
    model = reduced_model(design)
    K = np.array(cs.K)
    lo_r, hi_r = cs.u_ratio_range
    wrong = 0
    iv = cs.stable_interval()
    if cs.stability.status == "unstable_at_U0":
        wrong += _exactly_stable(model, K, design, 1.0)
    if iv is None:
        assert cs.stability.status in ("unstable_at_U0", "not_resolved", "U0_outside_range")
        assert cs.stability.reason
    else:
        lo = lo_r if iv[0] is None else iv[0]
        hi = hi_r if iv[1] is None else iv[1]
        assert lo < 1.0 < hi
        w = hi - lo
        inside = lo + w * np.array([1e-4, 0.01, 0.1, 0.3, 0.5, 0.7, 0.9, 0.99, 1 - 1e-4])
        wrong += sum(not _exactly_stable(model, K, design, u) for u in np.r_[inside, 1.0])
        for end, sign in ((iv[0], -1), (iv[1], 1)):
            if end is not None:
                u = end + sign * max(1e-4 * w, 1e-9)
                if lo_r < u < hi_r:
                    wrong += _exactly_stable(model, K, design, u)
    for a, b in cs.stable_ranges:  # every range reported stable is stable
        wrong += sum(not _exactly_stable(model, K, design, u)
                     for u in a + (b - a) * np.array([1e-3, 0.5, 1 - 1e-3]))
    return wrong


@pytest.mark.parametrize("chunk", range(4))
def test_reported_intervals_agree_with_exact_routh_hurwitz(chunk):
    bad = []
    for d in CASES[chunk::4]:
        cs = find_crossings(d)
        if _check(d, cs):
            bad.append((d.vehicle.name, d.U0, d.z_GB, d.alpha, d.T_C, d.K, cs.stability))
    assert not bad, bad


def test_the_sample_reaches_the_hard_cases():
    """The property test must see slow controllers, unstable explicit gains and
    unresolved intervals, or it proves little."""
    status = [find_crossings(d).stability.status for d in CASES]
    assert max(d.T_C for d in CASES) > 1000 and min(d.T_C for d in CASES) < 0.1
    assert status.count("unstable_at_U0") >= 5 and status.count("stable") >= 50


def test_slow_controller_is_never_reported_wrongly_stable():
    """Issue 8: crossings --tc 1000 said stable for 0.4546 < U/U0 < 1.364, but the loop
    has an eigenvalue of +0.496 at U/U0 = 1.2."""
    d = load_design()
    cs = find_crossings(d, 1000.0)
    assert cs.stable_interval() is None and cs.stability.status == "not_resolved"
    model = reduced_model(d)
    assert not _exactly_stable(model, np.array(cs.K), d, 1.2)
    assert _check(d, cs) == 0
    # the range below the first Hopf point, away from U0, is stable and is reported
    assert any(a < 0.3 < b for a, b in cs.stable_ranges)


def test_explicit_gains_unstable_at_U0_are_said_to_be():
    d = load_design(None, ["controller.K=[-0.3547,2.1885,-3.3851,-0.000335]"])
    cs = find_crossings(d)
    assert cs.stable_interval() is None and cs.stability.status == "unstable_at_U0"
    ev = np.linalg.eigvals(closed_loop_matrix(reduced_model(d), cs.K, d.U0))
    assert ev.real.max() > 0.09


def test_baseline_interval_unchanged():
    lo, hi = find_crossings(load_design()).stable_interval()
    assert lo == pytest.approx(0.2128406781816, rel=1e-9) and hi == pytest.approx(1.047841282902, rel=1e-9)


@pytest.mark.parametrize("window", [("0.05", "5"), ("5", "60"), ("60", "5000")])
def test_map_boundaries_bound_the_exactly_stable_region(window):
    """On wide T_C' windows, wherever the exact test changes between neighbouring grid
    points of a level, a map boundary lies between them."""
    d = load_design(None, [f"map.T_C=[{window[0]}, {window[1]}]"])
    m = bifurcation_map(d, levels=12, l1=False)
    model = reduced_model(d)
    from workbench.model.control_law import family_gains

    u = np.linspace(*m.u_ratio_range, 61)
    misses = []
    for T, K in zip(m.T_C_levels, family_gains(d, m.T_C_levels), strict=True):
        pts = np.concatenate([b.u_ratio[np.isclose(b.T_C, T, rtol=0, atol=0)] for b in m.boundaries])
        st = [_exactly_stable(model, K, d, x) for x in u]
        for a, b, sa, sb in zip(u[:-1], u[1:], st[:-1], st[1:], strict=True):
            if sa != sb and not np.any((pts > a) & (pts < b)):
                misses.append((float(T), float(a), float(b)))
    assert not misses, misses


@pytest.mark.parametrize("window", [(0.05, 5.0), (5.0, 60.0), (60.0, 5000.0)])
def test_map_region_I_is_exactly_stable(window):
    """The map's shading: a cell is region I exactly when the exact test says stable."""
    from workbench.linear.regions import region_grid
    from workbench.model.control_law import family_gains

    d = load_design(None, [f"map.T_C=[{window[0]}, {window[1]}]"])
    g = region_grid(d, np.linspace(0.05, 2.0, 30), np.geomspace(*window, 20))
    model = reduced_model(d)
    K = family_gains(d, g.T_C)
    wrong = [(float(T), float(u)) for i, T in enumerate(g.T_C) for j, u in enumerate(g.u_ratio)
             if (g.n_real[i, j] == 0 and g.n_pairs[i, j] == 0) != _exactly_stable(model, K[i], d, u)]
    assert not wrong, wrong
