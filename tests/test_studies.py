"""The seed paper's Section 5 studies: the facts it states, reproduced as data."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.model.design import load_design
from workbench.paper.studies import run_study


@pytest.fixture(scope="module")
def design():
    return load_design()


def test_papoulias_fig7_reversal_speed_fixed_in_knots(design):
    """'the pitchfork line moves to the left, [but] in dimensional speeds this line
    remains nearly constant' (Section 5.1): here exactly, it is a plant property."""
    st = run_study(design, "speed", levels=40)
    kt = [r["reversal_speed_kt"] for r in st.rows]
    assert np.ptp(kt) < 1e-9 and kt[0] == pytest.approx(1.1, abs=0.05)


def test_papoulias_fig8_reversal_speed_grows_with_zGB(design):
    st = run_study(design, "metacentric", levels=40)
    kt = [r["reversal_speed_kt"] for r in st.rows]
    assert np.all(np.diff(kt) > 0)
    assert kt[-1] == pytest.approx(2.2, abs=0.05)  # docs/vehicles.md: about 2.2 kt at 12 cm


def test_papoulias_fig9_reversal_vanishes_with_bow_planes(design):
    st = run_study(design, "bowplanes", levels=40)
    assert st.rows[0]["reversal_speed_kt"] > st.rows[1]["reversal_speed_kt"]
    assert st.rows[-1]["reversal_speed_kt"] is None  # alpha = 1: no reversal
    assert st.rows[-1]["region_I_fraction"] > st.rows[0]["region_I_fraction"]


def test_papoulias_fig14_maps_identical_criticality_not(design):
    st = run_study(design, "planes", levels=60)
    a, b = st.family.maps
    for x, y in zip(a.boundaries, b.boundaries, strict=True):
        np.testing.assert_allclose(x.u_ratio, y.u_ratio, rtol=1e-9)
    sa = np.concatenate([x.l1 for x in a.boundaries if x.kind == "hopf"])
    sb = np.concatenate([x.l1 for x in b.boundaries if x.kind == "hopf"])
    assert np.any(np.sign(sa) != np.sign(sb))  # the nonlinear verdict changes


def test_lowspeed_study_moves_pitchfork_past_U0(design):
    st = run_study(design, "lowspeed", levels=40)
    u_p = [m.boundary("P").u_ratio[0] for m in st.family.maps]
    assert u_p[-1] > 1.0  # Fig. 11: the reversal line crosses into U > U0 at high z_GB


def test_study_cli(cli, tmp_path):
    fig = tmp_path / "s.png"
    r = cli("study", "planes", "--set", "map.levels=30", "-o", fig, "--json", tmp_path / "s.json")
    assert r.code == 0 and fig.exists()
    r = cli("study", "nonsense")
    assert r.code == 2 and "invalid choice" in r.err
