"""linear.regions: the map's strips with exact edges against the grid of direct
eigenvalue counts, and region I against the exact Hurwitz test."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from workbench.linear.charpoly import charpoly_basis, charpoly_magnitudes
from workbench.linear.regions import REGION_CODES, region_codes, region_grid, region_label, region_strips
from workbench.linear.stability import STABLE, hurwitz_status
from workbench.model.control_law import family_gains
from workbench.model.design import load_design
from workbench.model.dynamics import reduced_model


@pytest.fixture(scope="module")
def baseline():
    return load_design()


def test_labels_and_codes_agree():
    for nr in range(5):
        for npair in range(3):
            assert REGION_CODES[int(region_codes(nr, npair))] == region_label(nr, npair)


def test_strips_read_the_direct_eigenvalue_count_away_from_their_edges(baseline):
    """A short sub-piece next to a crossing (T_C' 6, U/U0 1.022-1.04: III, once shown as II)
    is found by the probes close to each strip's end."""
    T = np.linspace(1.0, 12.0, 23)
    window = (0.2, 2.0)
    st = region_strips(baseline, T, window)
    rng = np.random.default_rng(5)
    u = np.sort(rng.uniform(*window, 300))
    grid = region_grid(baseline, u, T)
    codes = region_codes(grid.n_real, grid.n_pairs)
    read = st.sample(u, T)
    edges = np.r_[st.u_lo, st.u_hi]
    far = np.min(np.abs(u[None, :] - edges[:, None]), axis=0) > 1e-6
    assert far.sum() > 250
    np.testing.assert_array_equal(read[:, far], codes[:, far])
    assert 0.0 < st.area_fraction(0) < 1.0


def test_region_I_is_where_the_exact_hurwitz_test_says_stable(baseline):
    T = np.array([2.0, 4.75, 9.0])
    u = np.linspace(0.15, 2.0, 241)
    grid = region_grid(baseline, u, T)
    model = reduced_model(baseline)
    P0, PK = charpoly_basis(model, 4)
    for i, K in enumerate(family_gains(baseline, T)):
        c = P0 + np.tensordot(K, PK, axes=(0, 0))
        status = hurwitz_status(c, charpoly_magnitudes(model, K), u)
        decided = status != 0
        in_I = (grid.n_real[i] == 0) & (grid.n_pairs[i] == 0)
        np.testing.assert_array_equal(in_I[decided], (status == STABLE)[decided])


DESIGNS = Path(__file__).resolve().parents[1] / "designs"


#: every shipped design (a schedule's rows are its knots' family)
MAPPED = sorted(p.stem for p in DESIGNS.glob("*.toml"))


@pytest.mark.parametrize("name", MAPPED)
def test_every_shipped_designs_strips_agree_with_the_direct_count(name):
    d = load_design(DESIGNS / f"{name}.toml")
    T = np.linspace(*d.T_C_range, 12)
    st = region_strips(d, T, d.u_ratio_range)
    u = np.sort(np.random.default_rng(1).uniform(*d.u_ratio_range, 400))
    grid = region_grid(d, u, T)
    far = np.min(np.abs(u[None, :] - np.r_[st.u_lo, st.u_hi][:, None]), axis=0) > 1e-6
    np.testing.assert_array_equal(st.sample(u, T)[:, far], region_codes(grid.n_real, grid.n_pairs)[:, far])
