"""Bifurcation maps: points are exact crossings, curves are joined and labelled,
regions agree with the eigenvalues, families overlay."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.bifurcation.maps import bifurcation_map, map_family
from workbench.linear.crossings import find_crossings
from workbench.linear.eigen import closed_loop_eigenvalues
from workbench.linear.regions import region_label
from workbench.model.design import load_design


@pytest.fixture(scope="module")
def bmap():
    return bifurcation_map(load_design(), regions=(60, 120))


def test_baseline_map_has_the_papers_curves(bmap):
    labels = [b.label for b in bmap.boundaries]
    assert labels[0] == "P" and labels[1:] == [f"H{i}" for i in range(1, len(labels))]
    assert len(labels) >= 4  # P and three Hopf curves (the paper's Fig. 3 has H1-H3 + H4)
    P = bmap.boundary("P")
    assert len(P.T_C) == len(bmap.T_C_levels) and np.ptp(P.u_ratio) < 1e-12


def test_map_points_are_exact_crossings(bmap):
    """Every point of a curve is an exact crossing along U/U0 at its level, except a
    Hopf curve's inserted turning point in T_C' (a tangency: a double root there, tested
    in test_hopf_curve_tip_is_the_exact_turning_point_on_fine_and_coarse_maps)."""
    d = bmap.design
    for b in bmap.boundaries:
        T = np.asarray(b.T_C)
        tips = {i for i in range(1, len(T) - 1) if (T[i] - T[i - 1]) * (T[i + 1] - T[i]) < 0
                and T[i] not in set(bmap.T_C_levels)}
        for i in np.linspace(0, len(b.T_C) - 1, 7).astype(int):
            i = i + 1 if i in tips else i
            cs = find_crossings(d, T_C=b.T_C[i])
            hit = [c for c in cs.crossings if abs(c.u_ratio - b.u_ratio[i]) < 1e-10]
            assert len(hit) == 1 and hit[0].kind == b.kind


def test_every_crossing_belongs_to_one_curve(bmap):
    d = bmap.design
    for T in bmap.T_C_levels[::37]:
        for c in find_crossings(d, T_C=T).crossings:
            owners = [b.label for b in bmap.boundaries
                      if np.any((np.abs(b.T_C - T) < 1e-12) & (np.abs(b.u_ratio - c.u_ratio) < 1e-10))]
            assert len(owners) == 1, (T, c)


def test_curves_are_continuous(bmap):
    """Consecutive points of a curve are near each other in (u, log omega): no curve
    jumps between branches."""
    for b in bmap.boundaries:
        if b.kind == "hopf":
            assert np.max(np.abs(np.diff(np.log(b.omega)))) < 0.3
            assert np.max(np.abs(np.diff(b.u_ratio))) < 0.3


def test_hopf_labels_ordered_by_median_speed(bmap):
    med = [np.median(b.u_ratio) for b in bmap.boundaries if b.kind == "hopf"]
    assert med == sorted(med)


def test_regions_agree_with_eigenvalues(bmap):
    g = bmap.regions
    rng = np.random.default_rng(3)
    for _ in range(40):
        i, j = rng.integers(len(g.T_C)), rng.integers(len(g.u_ratio))
        ev = closed_loop_eigenvalues(bmap.design, g.u_ratio[j], g.T_C[i])
        unstable = ev[ev.real > 0]
        pairs = int(np.sum(unstable.imag > 1e-9))
        assert g.n_pairs[i, j] == pairs and g.n_real[i, j] == len(unstable) - 2 * pairs


def test_design_point_is_in_region_I(bmap):
    g = bmap.regions
    i = np.argmin(np.abs(g.T_C - bmap.design.T_C))
    j = np.argmin(np.abs(g.u_ratio - 1.0))
    assert g.labels[i, j] == "I"
    assert region_label(1, 0) == "II" and region_label(0, 1) == "III"


def test_left_of_pitchfork_is_region_II(bmap):
    g = bmap.regions
    u_p = bmap.boundary("P").u_ratio[0]
    assert set(g.labels[:, g.u_ratio < u_p - 0.01].ravel()) == {"II"}


def test_plane_scale_leaves_map_unchanged():
    a = bifurcation_map(load_design(), levels=60)
    b = bifurcation_map(load_design(None, ["plane_scale=0.1"]), levels=60)
    assert [x.label for x in a.boundaries] == [x.label for x in b.boundaries]
    for x, y in zip(a.boundaries, b.boundaries, strict=True):
        np.testing.assert_allclose(x.u_ratio, y.u_ratio, rtol=1e-9)


def test_family_over_zGB_moves_pitchfork_with_sqrt():
    fam = map_family(load_design(), "z_GB", [0.03, 0.12], levels=40)
    u = [m.boundary("P").u_ratio[0] for m in fam.maps]
    assert u[1] / u[0] == pytest.approx(2.0, rel=1e-10)
    assert fam.to_dict()["values"] == [0.03, 0.12]


def test_map_json_contract(bmap):
    d = bmap.to_dict()
    assert set(d) >= {"design", "boundaries"}
    b = d["boundaries"][0]
    assert set(b) >= {"label", "kind", "points"}
    assert set(b["points"][0]) >= {"T_C", "u_ratio", "omega", "l1"}


def test_map_plot_content(bmap):
    import matplotlib

    matplotlib.use("Agg")
    ax = bmap.plot().ax
    for b in bmap.boundaries:
        parts = [ln for ln in ax.get_lines() if ln.get_gid() == b.label]
        # the runs of one boundary, drawn in criticality colours, share end points
        xs = np.concatenate([p.get_xdata()[(1 if k else 0):] for k, p in enumerate(parts)])
        ys = np.concatenate([p.get_ydata()[(1 if k else 0):] for k, p in enumerate(parts)])
        np.testing.assert_array_equal(xs, b.u_ratio)
        np.testing.assert_array_equal(ys, b.T_C)
        if b.kind == "hopf":
            for p in parts:  # each run has one sign of l1 and its colour
                sel = np.isin(b.u_ratio, p.get_xdata()[1:-1]) if len(p.get_xdata()) > 2 else None
                if sel is not None and sel.any():
                    crit = "supercritical" if np.all(b.l1[sel] < 0) else "subcritical"
                    assert np.all(np.sign(b.l1[sel]) == np.sign(b.l1[sel][0]))
                    from workbench.presentation.plots import CRITICALITY_COLOURS

                    assert p.get_color() == CRITICALITY_COLOURS[crit]
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "I stable" in legend and any(t.startswith("design point") for t in legend)
    assert "supercritical Hopf (l1 < 0)" in legend and "subcritical Hopf (l1 > 0)" in legend
    assert ax.get_xlabel().startswith("speed ratio") and "T_C'" in ax.get_ylabel()
    import matplotlib.pyplot as plt

    plt.close(ax.figure)


def test_near_horizontal_boundaries_reach_the_window_edge():
    """Issue 10: H2 left the map in mid-air at (1.87, 2.42), between two levels, because it
    is nearly horizontal there.  Its end is now solved on the edge U/U0 = 2: H = 0 at
    (2, T_C') exactly, and just above that T_C' the crossing is inside the window."""
    from workbench.bifurcation.maps import bifurcation_map
    from workbench.linear.crossings import find_crossings
    from workbench.model.design import load_design

    d = load_design()
    m = bifurcation_map(d)
    h2 = m.boundary("H2")
    k = int(np.argmax(h2.u_ratio))
    assert h2.u_ratio[k] == 2.0 and 2.3 < h2.T_C[k] < 2.42
    inside = [c for c in find_crossings(d, h2.T_C[k] + 1e-6).crossings if c.kind == "hopf"]
    assert any(abs(c.u_ratio - 2.0) < 1e-3 for c in inside)
    below = [c for c in find_crossings(d, h2.T_C[k] - 1e-3).crossings if c.kind == "hopf" and c.u_ratio > 1.5]
    assert not below


def test_region_strips_read_between_levels_follow_the_direct_eigenvalue_test():
    """The tuner's 64-level map read on four rows a level: edges interpolated between
    levels (and regions that end between levels collapsed to zero width) agree with
    the direct eigenvalue test on those rows better than the nearer level does, and
    on the levels themselves they are the strips."""
    from workbench.bifurcation.maps import bifurcation_map
    from workbench.linear.regions import region_codes, region_grid

    d = load_design()
    m = bifurcation_map(d, levels=64, strips=True, strip_halvings=12, l1=False)
    T = m.T_C_levels
    fine = np.linspace(T[0], T[-1], 4 * (len(T) - 1) + 1)
    u = np.linspace(*d.u_ratio_range, 400)
    direct = region_grid(d, u, fine)
    truth = region_codes(direct.n_real, direct.n_pairs)
    between = m.strips.sample(u, fine)
    nearest = m.strips.sample(u)[np.clip(np.round((fine - T[0]) / (T[1] - T[0])).astype(int), 0, len(T) - 1)]
    wrong_between, wrong_nearest = np.mean(between != truth), np.mean(nearest != truth)
    assert wrong_between < 0.7 * wrong_nearest and wrong_between < 0.006  # measured 0.0048 vs 0.0078
    assert np.array_equal(m.strips.sample(u, T), m.strips.sample(u))


def test_a_flattening_curve_reaches_the_edge_on_a_coarse_map_as_on_a_fine_one():
    """H2 flattens below the design point and leaves through U/U0 = 2 between two of
    the tuner's 64 levels: it is carried to the edge, column by column, where the
    400-level map ends it (T_C' 2.378), not left in mid-air at U/U0 1.34."""
    from workbench.bifurcation.maps import bifurcation_map

    d = load_design()
    ends = []
    for levels in (64, 400):
        m = bifurcation_map(d, levels=levels, l1=False)
        h2 = [b for b in m.boundaries if b.kind == "hopf" and min(b.T_C) < 2.5]
        assert len(h2) == 1
        k = int(np.argmin(h2[0].T_C))
        ends.append((h2[0].u_ratio[k], h2[0].T_C[k]))
    assert ends[0][0] == pytest.approx(2.0) and ends[1][0] == pytest.approx(2.0)
    assert ends[0][1] == pytest.approx(ends[1][1], abs=1e-9)


def test_tracker_keeps_two_crossing_curves_apart():
    """The map tracker on synthetic points: two straight curves that cross, in U/U0 and
    in frequency at the same level, stay two tracks through the crossing, each point on
    its own curve: only the linear prediction in (u, log omega) tells them apart."""
    from workbench.linear.curves import _track

    n = 20
    T = np.arange(n)
    ua, ub = 0.5 + 0.02 * T, 0.9 - 0.02 * T          # they cross at level 10
    wa, wb = np.log(0.1 + 0.001 * T), np.log(0.12 - 0.001 * T)  # equal at level 10 as well
    level = np.repeat(T, 2)
    u = np.ravel(np.column_stack([ua, ub]))
    w = np.ravel(np.column_stack([wa, wb]))
    tracks = _track(level, u, w, n, span=1.0)
    assert len(tracks) == 2 and all(len(t) == n for t in tracks)
    for tr in tracks:  # the two points of level 10 coincide; every other is on its own curve
        assert len({p % 2 for p in tr if p // 2 != 10}) == 1


def test_tracker_starts_a_new_track_where_a_curve_jumps():
    """A point beyond the gate (a curve that ends, another that begins elsewhere) starts a
    track of its own instead of joining the nearest one."""
    from workbench.linear.curves import _track

    level = np.array([0, 1, 2, 3, 4])
    u = np.array([0.5, 0.51, 0.52, 1.5, 1.51])
    w = np.log(np.full(5, 0.1))
    tracks = _track(level, u, w, 5, span=1.0)
    assert sorted(len(t) for t in tracks) == [2, 3]


def test_hopf_curve_tip_is_the_exact_turning_point_on_fine_and_coarse_maps():
    """Issue 19 item 3: H1 bottomed out at the nearest level, T_C' 4.862; its exact bottom
    (the margins table's) is 4.827594 at U/U0 0.70979.  Checked directly: just below the
    inserted T_C' the defining function has no sign change near the tip, just above it
    has two, one on each side of the tip's U/U0."""
    from workbench.linear.charpoly import charpoly_basis
    from workbench.linear.curves import _defining_value
    from workbench.linear.margins import tc_margins
    from workbench.model.control_law import family_gains
    from workbench.model.dynamics import reduced_model

    d = load_design()
    tips = []
    for levels in (400, 64):
        H1 = bifurcation_map(d, levels=levels, l1=False).boundary("H1")
        i = int(np.argmin(H1.T_C))
        tips.append((H1.T_C[i], H1.u_ratio[i]))
        assert 0 < i < len(H1.T_C) - 1  # inside the curve, between its two sides
    (T4, u4), (T64, u64) = tips
    assert T4 == pytest.approx(4.827594, abs=5e-7) and u4 == pytest.approx(0.70979, abs=5e-6)
    assert T64 == pytest.approx(T4, rel=1e-12) and u64 == pytest.approx(u4, abs=1e-12)
    ev = tc_margins(d, sides=("above",)).above  # the margins table's event: H1 enters the range
    assert ev.T_C == pytest.approx(T4, rel=2e-5)
    P0, PK = charpoly_basis(reduced_model(d), d.n_states)

    def coeffs_at(Ts):
        return P0 + np.tensordot(family_gains(d, Ts), PK, axes=(1, 0))

    us = np.linspace(u4 - 0.05, u4 + 0.05, 2001)
    for dT, changes in ((-1e-6, 0), (1e-6, 2)):
        f = np.array([_defining_value(coeffs_at, "hopf", u, T4 + dT) for u in us])
        idx = np.nonzero(np.sign(f[:-1]) != np.sign(f[1:]))[0]
        assert len(idx) == changes
        if changes:
            assert us[idx[0]] < u4 < us[idx[1] + 1]


def test_region_I_fraction_is_one_computation_for_compare_study_and_map():
    """Issue 19 item 7: region I of the baseline was 23.8 % (compare), 23.6 % (report) and
    23.5 % (study), three computations on three grids.  Now one (exact widths at the
    crossings on the map's levels); checked against an independent eigenvalue grid."""
    from workbench.linear.regions import region_grid
    from workbench.paper.studies import run_study
    from workbench.synthesis.compare import compare

    d = load_design()
    f_map = bifurcation_map(d, strips=True).region_I_fraction()
    f_cmp = compare([d]).summaries[0].region_I_fraction
    f_study = run_study(d, "metacentric").rows[0]["region_I_fraction"]
    assert f_map == f_cmp == f_study
    g = region_grid(d, np.linspace(*d.u_ratio_range, 400), np.linspace(*d.T_C_range, 160))
    assert g.stable_fraction() == pytest.approx(f_map, abs=0.005)


@pytest.mark.parametrize("levels", [400, 64])
@pytest.mark.parametrize("over", [[], ["U0=3.99"], ["U0=1.5"], ["U0=4.5", "alpha=1"], ["z_GB=0.12"]])
def test_no_curve_ends_in_mid_air(levels, over):
    """Issue 19 item 4: at U0 = 3.99 H2 ended in mid-air at U/U0 1.84 (it leaves through
    the window's side in the same cell as H3, and the two cancelled in the sign test),
    and on the tuner's 64 levels H4/H5 were one-point curves.  Every end of every curve
    lies on the window's edge."""
    m = bifurcation_map(load_design(None, over), levels=levels, l1=False)
    (ulo, uhi), T = m.u_ratio_range, m.T_C_levels
    for b in m.boundaries:
        assert len(b.T_C) > 1, b.label
        for e in (0, -1):
            t, u = b.T_C[e], b.u_ratio[e]
            assert t in (T[0], T[-1]) or min(abs(u - ulo), abs(u - uhi)) < 1e-9, (b.label, t, u)


def test_region_edges_without_a_curve_are_marked_and_change_no_stability():
    """Issue 19 item 4: a region edge with no curve (II/III right of H2) is where two
    unstable real eigenvalues meet into an unstable pair: drawn and explained in the
    legend; on both sides of it the direct test finds the loop unstable."""
    from workbench.model.control_law import family_gains
    from workbench.model.dynamics import reduced_model
    from workbench.model.plant import closed_loop_matrix
    from workbench.presentation.plots import plot_map

    d = load_design(None, ["U0=3.99"])
    m = bifurcation_map(d, strips=True)
    su, sT = m.strips.split_u, m.strips.split_T
    assert len(su) > 10
    model = reduced_model(d)
    for u, T in list(zip(su, sT, strict=True))[::7]:
        K = family_gains(d, [T])[0]
        for du in (-1e-6, 1e-6):
            ev = np.linalg.eigvals(closed_loop_matrix(model, K, (u + du) * d.U0))
            assert np.max(ev.real) > 1e-9
    ax = plot_map(m)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any("no boundary of stability" in t for t in labels)
