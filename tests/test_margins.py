"""Margins a reviewer signs (issue 10): in speed, in T_C', to coefficient uncertainty."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from workbench.linear.crossings import find_crossings
from workbench.linear.margins import KNOT, coefficient_sensitivity, speed_margins, tc_margins
from workbench.model.control_law import design_gains, family_gains
from workbench.model.design import load_design


def test_speed_margins_of_the_baseline_in_m_per_s_and_knots():
    """Issue 10: the upper limit is 4.8 % above U0 (1.0478 U0 = 2.83 m/s = 5.50 kn)."""
    d = load_design()
    m = speed_margins(d)
    assert m.hi == pytest.approx(1.0478, abs=1e-4) and m.lo == pytest.approx(0.2128, abs=1e-4)
    js = m.to_dict()
    assert js["hi"]["percent_from_U0"] == pytest.approx(4.78, abs=0.01)
    assert js["hi"]["knots"] == pytest.approx(1.0478 * 2.7 / KNOT, rel=1e-4)
    assert "5.50 kn" in m.text() and "Hopf" in js["hi"]["closed_by"]


def test_tc_margin_is_the_bottom_of_h1():
    """Issue 10: the design's T_C' = 4.75 is just below the bottom of H1 (T_C' 4.8276):
    there the stable range jumps from reaching the pitchfork at 0.2128 to starting at
    0.71.  Checked directly: 1e-4 below, the interval is the design's kind; 1e-4
    above, it starts at about 0.71."""
    d = load_design()
    m = tc_margins(d)
    e = m.above
    assert e is not None and e.kind == "jump" and e.T_C == pytest.approx(4.8276, abs=1e-4)
    for T, lo in ((e.T_C - 1e-4, 0.2128), (e.T_C + 1e-4, 0.71)):
        iv = find_crossings(d, K=family_gains(d, [T])[0]).stable_interval()
        assert iv[0] == pytest.approx(lo, abs=5e-3)
    assert m.below is None  # nothing abrupt down to T_C' / 3
    assert m.to_dict()["above"]["percent_from_design"] == pytest.approx(1.63, abs=0.01)


def test_coefficient_sensitivity_finds_what_the_direct_test_finds():
    """Each coefficient is moved by its own band from the vehicle file (issue 19 item 6:
    the report said "M_w +10 % ... within Roddy's 4-10 %" while the file's band for M_w
    is 5 %).  With M_w scaled by 1.05 and the nominal gains U0 is unstable: the
    eigenvalues there say so directly.  A vehicle without bands falls back to +-10 %."""
    from workbench.linear.eigen import closed_loop_eigenvalues

    d = load_design()
    s = coefficient_sensitivity(d)
    bands = dict(d.vehicle.bands)
    assert s.band("M_w") == bands["M_w"] == 0.05 and s.band("M_q") == bands["M_q"] == 0.10
    assert s.band("M_ds") == bands["M_delta"] and "roddy1990" in s.sources()
    assert "M_w +5 %" in s.lost()
    v = d.vehicle
    d2 = replace(d, vehicle=replace(v, M_w=1.05 * v.M_w))
    ev = closed_loop_eigenvalues(d2, 1.0, K=design_gains(d))
    assert np.max(ev.real) > 0
    row = {c: (a, b) for c, a, b in s.rows}
    assert row["Z_wdot"][0] is not None and row["Z_wdot"][1] is not None  # a weak coefficient
    s10 = coefficient_sensitivity(replace(d, vehicle=replace(v, bands=())))
    assert s10.band("M_w") == 0.10 and "M_w +10 %" in s10.lost() and "assumed" in s10.sources()


def test_tc_margins_searched_one_side_at_a_time_join_to_the_whole_search():
    """The report searches below and above on two processes: each side alone finds
    what the whole search finds, and a side that is not a side is refused."""
    d = load_design()
    whole = tc_margins(d)
    below, above = tc_margins(d, sides=("below",)), tc_margins(d, sides=("above",))
    assert below.above is None and above.below is None
    assert below.below == whole.below and above.above == whole.above
    with pytest.raises(ValueError, match="sides"):
        tc_margins(d, sides=("upwards",))
