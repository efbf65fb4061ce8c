"""The result protocol (issue 11): every result a command returns has ``to_dict()``
(strict JSON), ``text()`` and ``plot()``, and ``plot()`` always returns a
:class:`workbench.plots.ResultPlot` whose figure holds the axes it names; the CLI
prints the result's ``text()``, not a formatting of its own."""

from __future__ import annotations

import json

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from workbench.model.design import load_design
from workbench.presentation.plots import ResultPlot

from conftest import DESIGNS  # noqa: E402


def _results():
    from workbench.bifurcation.cycles import cycle_branches
    from workbench.bifurcation.maps import bifurcation_map, map_family
    from workbench.linear.crossings import find_crossings
    from workbench.linear.eigen import eigen_sweep, eigenvalues_at
    from workbench.linear.trim import trim_map
    from workbench.synthesis.compare import compare
    from workbench.timedomain.loss import dynamic_loss
    from workbench.timedomain.simulate import simulate

    d = load_design()
    integral = load_design(DESIGNS / "suboff-integral.toml")
    return {
        "eig": lambda: eigenvalues_at(integral, 1.0),
        "sweep": lambda: eigen_sweep(d, np.linspace(0.1, 2.0, 60)),
        "crossings": lambda: find_crossings(d),
        "map": lambda: bifurcation_map(d, levels=24),
        "family": lambda: map_family(d, "z_GB", [0.03, 0.06], levels=16),
        "simulate": lambda: simulate(integral, 0.9, duration=200.0),
        "cycles": lambda: cycle_branches(d, max_amplitude_deg=10.0),
        "loss": lambda: dynamic_loss(d, n_u=6, n_T=4, duration=200.0),
        "trim": lambda: trim_map(d.with_(x_GB=0.005), [0.0, 0.005], levels=3, n_u=40),
        "compare": lambda: compare([d, integral]),
    }


RESULTS = _results()


@pytest.mark.parametrize("name", sorted(RESULTS))
def test_every_result_has_to_dict_text_and_plot(name):
    r = RESULTS[name]()
    json.dumps(r.to_dict(), allow_nan=False)  # strict JSON
    t = r.text()
    assert isinstance(t, str) and t.strip()
    p = r.plot()
    try:
        assert isinstance(p, ResultPlot)
        assert p.axes.ndim == 2 and p.lines.shape == p.axes.shape
        assert all(a.figure is p.figure for a in p.axes.flat)
        assert p.ax is p.axes.flat[0]
    finally:
        plt.close(p.figure)


def test_a_result_draws_into_the_axes_it_is_given():
    from workbench.linear.eigen import eigenvalues_at

    fig, ax = plt.subplots()
    try:
        p = eigenvalues_at(load_design(), 1.0).plot(ax=ax)
        assert p.ax is ax and p.figure is fig
        assert len(p.lines[0, 0]) >= 1  # the eigenvalue markers
    finally:
        plt.close(fig)


@pytest.mark.parametrize("command", [["eig", "--u-ratio", "1.2"], ["crossings"]])
def test_the_cli_prints_the_results_text(cli, command):
    from workbench.bifurcation.normal_form import with_normal_forms
    from workbench.linear.crossings import find_crossings
    from workbench.linear.eigen import eigenvalues_at

    r = cli(command[0], DESIGNS / "suboff-integral.toml", *command[1:])
    assert r.code == 0, r.err
    d = load_design(DESIGNS / "suboff-integral.toml")
    expected = (eigenvalues_at(d, 1.2).text() if command[0] == "eig"
                else with_normal_forms(find_crossings(d))[0].text())
    assert r.out.strip() == expected.strip()


def test_eig_json_keys_unchanged(cli, tmp_path):
    out = tmp_path / "e.json"
    r = cli("eig", "--u-ratio", "0.9", "--json", out, "-o", tmp_path / "e.png")
    assert r.code == 0 and (tmp_path / "e.png").exists()
    d = json.loads(out.read_text())
    assert set(d) == {"design", "T_C", "u_ratio", "K", "eigenvalues", "units"}
    assert len(d["eigenvalues"]) == 4 and d["units"] == "1/s"


def test_a_slow_mode_is_printed_with_its_sign_not_as_a_neutral_zero():
    """A clicked point of the baseline at U/U0 0.297, T_C' 8.97 (region I) has the slow
    depth mode at -5.5e-06 1/s.  Its readout printed "0.0000", which reads as a neutral
    eigenvalue in a region called stable; now it prints -5.51e-06, and a structurally zero
    eigenvalue (rounding, below NEGLIGIBLE_RATE) still prints 0.0000."""
    from workbench._format import NEGLIGIBLE_RATE, eigenvalue_text
    from workbench.linear.readout import point_readout

    r = point_readout(load_design(), 0.297, 8.97)
    slow = min((e for e in r.eigenvalues if abs(e.imag) < 1e-12), key=abs)
    assert -1e-5 < slow.real < 0 and r.region == "I"
    line = next(x for x in r.text().splitlines() if x.startswith("eigenvalues:"))
    assert f"{slow.real:.2e}" in line and "0.0000" not in line
    assert eigenvalue_text(NEGLIGIBLE_RATE / 10) == eigenvalue_text(-NEGLIGIBLE_RATE / 10) == "0.0000"
    assert eigenvalue_text(-0.49364) == "-0.4936"
    assert eigenvalue_text(complex(-3e-6, 0.2409)) == "-3.00e-06 +- 0.2409j"
