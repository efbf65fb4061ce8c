"""Vehicle data against the published reports, and validation of vehicle files."""

from __future__ import annotations

from pathlib import Path

import pytest

from workbench.errors import InputError
from workbench.model.vehicles import load_vehicle, preset_names
from workbench.model.vehicles.hull import FT

PRESET_DIR = Path(__file__).resolve().parents[1] / "workbench" / "model" / "vehicles" / "presets"


def test_presets_shipped():
    assert {"suboff", "npsauv"} <= set(preset_names())


def test_roddy1990_stability_index():
    # Roddy (1990) prints G_v = -1.162874 (7 digits).
    assert load_vehicle("suboff").stability_index == pytest.approx(-1.162874, abs=5e-7)


def test_roddy1990_mass_is_twice_volume_over_L_cubed():
    # Table 1 in Roddy's units: volume 24.9899 ft^3, LBP 13.9792 ft (4.261 m is rounded).
    v = load_vehicle("suboff")
    assert 2 * 24.9899 / 13.9792**3 == pytest.approx(v.m_prime, abs=5e-7)


def test_groves1989_hull_volume():
    # Groves et al. (1989): bare-hull volume 24.692 ft^3 = 0.6992 m^3.
    hull = load_vehicle("suboff").hull
    assert hull.volume() / FT**3 == pytest.approx(24.692, abs=5e-4)
    assert hull.volume() == pytest.approx(0.6992, abs=5e-5)


def test_groves1989_planform_integral():
    # planform area 20.28 ft^2, i.e. integral of b dx / L^2 = 0.1038 with L = LBP.
    v = load_vehicle("suboff")
    assert v.hull.planform_area() / FT**2 == pytest.approx(20.28, abs=5e-3)
    assert v.hull.planform_area() / v.L**2 == pytest.approx(0.1038, abs=5e-5)


def test_groves1989_hull_length_and_radius():
    v = load_vehicle("suboff")
    assert v.hull.length / FT == pytest.approx(14.291667, abs=1e-6)
    assert v.hull.beam(v.hull.x_front - 5.0 * FT) == pytest.approx(2 * 0.8333333 * FT)


def test_healey1993_npsauv_mass_properties():
    v = load_vehicle("npsauv")
    assert v.W == pytest.approx(53400.0, rel=1e-6)
    assert v.I_y == pytest.approx(13587.0)
    # block-shaped hull of width 0.53 m over the length 5.3 m
    assert v.hull.planform_area() == pytest.approx(0.53 * 5.3)


def test_npsauv_bow_planes_mapped_to_project_convention():
    # Source: each of two bow planes Z'db = -0.013, M'db = +0.0035 (bow up for a positive
    # angle).  Project convention: alpha > 0 adds to the stern planes' moment.
    v = load_vehicle("npsauv")
    assert v.Z_db == pytest.approx(2 * 0.013)
    assert v.M_db == pytest.approx(-2 * 0.0035)
    assert v.M_db * v.M_ds > 0  # same sign of moment as the stern planes
    # a force at the bow (x > 0) gives M = -x Z: the planes sit forward of the origin
    assert -v.M_db / v.Z_db > 0


def test_suboff_assumptions_are_marked():
    assumed = set(load_vehicle("suboff").assumptions())
    assert {"bow_planes.Z_delta", "bow_planes.M_delta", "defaults.C_D",
            "defaults.delta_sat"} == assumed


def test_every_preset_value_has_provenance():
    for name in preset_names():
        v = load_vehicle(name)
        for key, p in v.provenance.items():
            assert p.assumed or p.source, key


# -- validation -----------------------------------------------------------------------

def _write_variant(tmp_path, old: str, new: str) -> Path:
    text = (PRESET_DIR / "suboff.toml").read_text()
    assert old in text, old
    p = tmp_path / "veh.toml"
    p.write_text(text.replace(old, new, 1))
    return p


BAD_VEHICLES = [
    ("typo key", "Z_wdot = {", "Z_wdto = {", "unknown key (did you mean 'Z_wdot'?)"),
    ("missing key", 'Z_qdot = { value = -0.000633, source = "roddy1990", note = "Table 4" }', "",
     "key 'hydrodynamics.Z_qdot': missing required key"),
    ("wrong type", "value = 4.261,", 'value = "long",', "must be a number, got str"),
    ("no provenance", 'M_q    = { value = -0.003702, source = "roddy1990", note = "Table 4" }',
     "M_q = { value = -0.003702 }", "has no provenance"),
    ("L <= 0", "value = 4.261,", "value = -4.261,", "key 'constants.L' = -4.261: must be > 0"),
    ("m' <= 0", "value = 0.018296,", "value = 0.0,", "key 'mass.m_prime' = 0.0: must be > 0"),
    ("I_y' <= 0", "value = 0.001084,", "value = -0.001,", "key 'mass.Iy_prime' = -0.001: must be > 0"),
    ("D_v <= 0", "Z_wdot = { value = -0.014529,", "Z_wdot = { value = 0.5,",
     "mass matrix is not positive definite"),
    ("nan", "value = 4.261,", "value = nan,", "must be a finite number"),
    ("bad hull", 'profile = "groves1989"', 'profile = "cigar"', "unknown hull profile"),
]


@pytest.mark.parametrize("case, old, new, message", BAD_VEHICLES, ids=[c[0] for c in BAD_VEHICLES])
def test_bad_vehicle_file_refused(tmp_path, case, old, new, message):
    path = _write_variant(tmp_path, old, new)
    with pytest.raises(InputError) as exc:
        load_vehicle(path)
    text = str(exc.value)
    assert str(path) in text and message in text and "\n" not in text


@pytest.mark.parametrize("case, old, new, message", BAD_VEHICLES, ids=[c[0] for c in BAD_VEHICLES])
def test_bad_vehicle_file_cli_exit_2(tmp_path, cli, case, old, new, message):
    path = _write_variant(tmp_path, old, new)
    r = cli("crossings", "--set", f"vehicle={path}", "--json", tmp_path / "out.json")
    assert r.code == 2
    assert r.err.count("\n") == 1 and message in r.err and "Traceback" not in r.err
    assert not (tmp_path / "out.json").exists()


def test_invalid_toml_refused(tmp_path):
    p = tmp_path / "v.toml"
    p.write_text("[vehicle\nname=")
    with pytest.raises(InputError, match="invalid TOML"):
        load_vehicle(p)


def test_user_vehicle_table_hull(tmp_path):
    text = (PRESET_DIR / "npsauv.toml").read_text().replace('name = "npsauv"', 'name = "mine"')
    p = tmp_path / "mine.toml"
    p.write_text(text)
    v = load_vehicle(p)
    assert v.name == "mine" and v.hull.profile == "table"


def test_vehicle_without_bow_planes_refuses_alpha(tmp_path):
    text = (PRESET_DIR / "suboff.toml").read_text()
    start = text.index("[bow_planes]")
    end = text.index("[hull]")
    p = tmp_path / "nobow.toml"
    p.write_text(text[:start] + text[end:])
    from workbench.model.design import load_design

    assert load_design(None, [f"vehicle={p}"]).alpha == 0.0
    with pytest.raises(InputError, match="no bow planes"):
        load_design(None, [f"vehicle={p}", "alpha=0.5"])


@pytest.mark.parametrize("old, new, words", [
    # x_nose = 7.2e16 m gave "need at least one array to concatenate" (exit 1) building
    # the hull's quadrature nodes
    ("x_nose = { value = 2.01296", "x_nose = { value = 7.2e16", ["hull.x_nose", "4.356"]),
    # defaults.delta_sat = 1.8e-303 gave NaN in the JSON (exit 1); a design's delta_sat
    # was already bounded below by 1e-4
    ("delta_sat = { value = 0.4", "delta_sat = { value = 1.8e-303", ["defaults.delta_sat", "0.0001"]),
])
def test_vehicle_values_the_20x_campaign_found_are_one_line(cli, tmp_path, old, new, words):
    """Issue 20 campaign (20x fuzz): mutated vehicle files that were internal errors."""
    from importlib import resources

    text = (resources.files("workbench.model.vehicles") / "presets" / "suboff.toml").read_text()
    assert old in text
    (tmp_path / "v.toml").write_text(text.replace(old, new))
    d = tmp_path / "d.toml"
    d.write_text('vehicle = "v.toml"\nU0 = 2.7\nz_GB = 0.03\nT_C = 4.75\n')
    r = cli("crossings", d)
    assert r.code == 2 and r.err.count("\n") == 1 and all(w in r.err for w in words), r.err


def test_one_list_and_one_code_perturb_the_coefficients():
    """vehicles.BAND_ATTRIBUTES is the list; Vehicle.scaled the code (the sweep's
    perturbed() and the sensitivity use it), and it checks the mass matrix."""
    from dataclasses import replace

    from workbench.linear.margins import COEFFICIENTS as SENSITIVITY
    from workbench.model.design import load_design
    from workbench.model.vehicles.vehicle import BAND_ATTRIBUTES, BAND_KEYS
    from workbench.synthesis.sweep import COEFFICIENTS as SWEEP
    from workbench.synthesis.sweep.spec import perturbed

    assert tuple(BAND_ATTRIBUTES) == BAND_KEYS and SWEEP is BAND_ATTRIBUTES
    assert set(SENSITIVITY) <= set(BAND_ATTRIBUTES.values())
    d = load_design()
    v = d.vehicle
    w = v.scaled({"Z_delta": 1.1, "M_w": 0.9})
    assert w.Z_ds == v.Z_ds * 1.1 and w.M_w == v.M_w * 0.9 and w.M_ds == v.M_ds
    assert v.scaled({"Z_ds": 1.1}) == replace(v, Z_ds=v.Z_ds * 1.1)  # attribute names too
    assert v.scaled({"Z_w": 1.0}) is v
    assert perturbed(d, {"Z_delta": 1.1}).vehicle == v.scaled({"Z_delta": 1.1})
    f = (v.m_prime + 1.0) / v.Z_wdot  # m' - Z'_wdot = -1: no longer positive definite
    with pytest.raises(InputError, match="mass matrix"):
        v.scaled({"Z_wdot": f})
    with pytest.raises(InputError, match="unknown coefficient"):
        v.scaled({"x_G": 1.1})
