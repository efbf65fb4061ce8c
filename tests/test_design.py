"""Design files: the shipped designs, the built-in baseline, overrides and validation."""

from __future__ import annotations

from pathlib import Path

import pytest

from workbench.errors import InputError
from workbench.model.design import DESIGN_KEYS, load_design

from conftest import DESIGNS, examples


def test_builtin_baseline_equals_designs_file():
    a = load_design().to_dict()
    b = load_design(DESIGNS / "suboff-baseline.toml").to_dict()
    a.pop("source"), b.pop("source")
    assert a == b


@pytest.mark.parametrize("name, key, value", [
    ("suboff-baseline", "z_GB", 0.03), ("suboff-high-zgb", "z_GB", 0.12),
    ("suboff-bowplanes", "alpha", 1.0), ("suboff-slow", "U0", 0.9),
    ("npsauv-baseline", "vehicle", "npsauv")])
def test_shipped_designs(name, key, value):
    d = load_design(DESIGNS / f"{name}.toml")
    assert d.to_dict()[key] == value
    assert d.name == name


def test_defaults_come_from_vehicle():
    d = load_design()
    assert (d.delta_sat, d.C_D, d.u_ratio_range, d.T_C_range, d.levels) == (0.4, 0.6, (0.05, 2.0), (0.5, 30.0), 400)
    assert d.T_C_seconds == pytest.approx(4.75 * 4.261 / 2.7)


def test_overrides_are_typed():
    d = load_design(None, ["z_GB=0.12", "map.u_ratio=[0.1, 1.5]", "vehicle=npsauv", "U0=2"])
    assert (d.z_GB, d.u_ratio_range, d.vehicle.name, d.U0) == (0.12, (0.1, 1.5), "npsauv", 2.0)


def test_with_revalidates():
    d = load_design()
    assert d.with_(alpha=0.5).alpha == 0.5
    with pytest.raises(InputError, match="alpha"):
        d.with_(alpha=5)


BAD = [
    ("unknown key", "zGB = 0.1\n", "unknown key (did you mean 'z_GB'?)"),
    ("missing key", None, "key 'T_C': missing required key"),
    ("wrong type", 'U0 = "fast"\n', "key 'U0' = 'fast': must be a number, got str"),
    ("U0 <= 0", "U0 = 0\n", "key 'U0' = 0: must be from 0.1 to 25 (m/s)"),
    ("z_GB <= 0", "z_GB = -0.01\n", "key 'z_GB' = -0.01: must be > 0"),
    ("alpha > 1", "alpha = 1.5\n", "key 'alpha' = 1.5: must be between 0"),
    ("T_C <= 0", "T_C = 0\n", "key 'T_C' = 0: must be from 0.01 to 10000"),
    ("plane_scale", "plane_scale = -1\n", "key 'plane_scale' = -1: must be from 0.01 to 100"),
    ("delta_sat", "delta_sat = 3\n", "key 'delta_sat' = 3: must be > 0 and <= pi/2"),
    ("map range", "[map]\nu_ratio = [2.0, 1.0]\n", "key 'map.u_ratio' = [2.0, 1.0]: must be [lo, hi]"),
    ("map levels", "[map]\nlevels = 2.5\n", "key 'map.levels' = 2.5: must be a whole number"),
    ("map typo", "[map]\nlevel = 20\n", "key 'map.level': unknown key"),
    ("vehicle", 'vehicle = "nosuch"\n', "key 'vehicle' = 'nosuch': not a preset"),
]


def _design_text(extra):
    base = {"vehicle": 'vehicle = "suboff"\n', "U0": "U0 = 2.7\n", "z_GB": "z_GB = 0.03\n",
            "T_C": "T_C = 4.75\n"}
    if extra is None:
        base.pop("T_C")
        return "".join(base.values())
    key = extra.split("=")[0].strip()
    base.pop(key, None)
    top = "".join(base.values())
    return top + extra


@pytest.mark.parametrize("case, extra, message", BAD, ids=[b[0] for b in BAD])
def test_bad_design_file(tmp_path, cli, case, extra, message):
    p = tmp_path / "d.toml"
    p.write_text(_design_text(extra))
    with pytest.raises(InputError) as exc:
        load_design(p)
    assert str(p) in str(exc.value) and message in str(exc.value)
    out = tmp_path / "map.png"
    r = cli("map", p, "-o", out)
    assert r.code == 2 and message in r.err and r.err.count("\n") == 1
    assert not out.exists()


@pytest.mark.parametrize("override, message", [
    ("nokey=1", "unknown design key"), ("z_GB", "expected KEY=VALUE"),
    ("z_GB=abc", "must be a number"), ("map.levels=1", "whole number from 2")])
def test_bad_override(cli, override, message):
    r = cli("crossings", "--set", override)
    assert r.code == 2 and "--set" in r.err and message in r.err


def test_all_override_keys_documented():
    assert set(DESIGN_KEYS) >= {"U0", "z_GB", "alpha", "T_C", "x_GB", "delta_sat", "C_D",
                                "plane_scale", "vehicle"}


def test_vehicle_path_relative_to_design(tmp_path):
    src = (DESIGNS.parent / "workbench" / "model" / "vehicles" / "presets" / "npsauv.toml").read_text()
    (tmp_path / "v").mkdir()
    (tmp_path / "v" / "auv.toml").write_text(src)
    p = tmp_path / "d.toml"
    p.write_text('vehicle = "v/auv.toml"\nU0 = 1.5\nz_GB = 0.061\nT_C = 4.75\n')
    assert load_design(p).vehicle.name == "npsauv"


def test_trim_not_yet_supported_is_clear(cli):
    r = cli("crossings", "--set", "x_GB=0.01")
    assert r.code == 2 and "x_GB != 0" in r.err and "study trim" in r.err


# -- issue 19 item 13, issue 20 item 3: design files written by tomli-w, vehicles rebased

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_TEXT = st.text(st.characters(blacklist_categories=("Cs",)), max_size=30)


def _equal_designs(a, b):
    da, db = a.to_dict(), b.to_dict()
    da.pop("source"), db.pop("source")
    da.pop("vehicle"), db.pop("vehicle")
    assert da == db and a.vehicle.path == b.vehicle.path


@settings(max_examples=examples(60), deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(name=_TEXT, desc=_TEXT, U0=st.floats(0.1, 25.0), z_GB=st.floats(1e-4, 2.0), T_C=st.floats(0.01, 1e4),
       alpha=st.floats(0.0, 1.0), C_D=st.floats(0.0, 10.0), ctl=st.sampled_from(["pole", "K", "lqr", "integral"]),
       studies=st.lists(st.sampled_from(["speed", "trim", "planes"]), max_size=2, unique=True))
def test_to_toml_round_trips_every_field(tmp_path, name, desc, U0, z_GB, T_C, alpha, C_D, ctl, studies):
    """Every design field, strings with quotes, backslashes and newlines included, reads
    back equal from the file that ``to_toml`` writes (was: a name with a quote did not load)."""
    d = load_design(None).with_(name=name, description=desc, U0=U0, z_GB=z_GB, T_C=T_C, alpha=alpha,
                                C_D=C_D)
    from dataclasses import replace

    from workbench.model.controllers import LQR, Explicit, Integral
    from workbench.model.design import LQRWeights

    if ctl == "K":
        d = replace(d, controller=Explicit(K=(0.5, -1.25, 3.0, 0.01),
                                           provenance=(("from", 'a "quoted" \\ path'), ("certified", (0.5, 1.5)))))
    elif ctl == "lqr":
        d = replace(d, controller=LQR(LQRWeights(Q=(1.0, 0.0, 2.5, 3.0), R=10.0)))
    elif ctl == "integral":
        d = replace(d, controller=Integral())
    d = replace(d, report_studies=tuple(studies))
    path = tmp_path / "x.toml"
    path.write_text(d.to_toml("a header\nwith two lines", path=path), encoding="utf-8")
    back = load_design(path)
    _equal_designs(d, back)
    assert back.controller_type == d.controller_type


def test_optimize_style_save_into_another_folder_keeps_the_vehicle(tmp_path):
    """Issue 20 item 3: a relative ``vehicle = "..."`` is rebased onto the folder the
    design is written to, so the copy analyses the same vehicle."""
    import shutil

    from workbench.model.vehicles.vehicle import preset_names  # noqa: F401

    src = tmp_path / "a"
    (src / "veh").mkdir(parents=True)
    import workbench.model.vehicles as wv

    preset = wv.load_vehicle("npsauv").path
    assert preset.startswith("preset:")
    from importlib import resources

    shutil.copy(resources.files("workbench.model.vehicles") / "presets" / "npsauv.toml", src / "veh" / "auv.toml")
    (src / "d.toml").write_text('vehicle = "veh/auv.toml"\nU0 = 1.5\nz_GB = 0.05\nT_C = 4.0\n')
    d = load_design(src / "d.toml")
    out = tmp_path / "b" / "c" / "copy.toml"
    out.parent.mkdir(parents=True)
    out.write_text(d.to_toml(path=out))
    back = load_design(out)
    assert back.vehicle.name == d.vehicle.name and back.vehicle.L == d.vehicle.L
    assert Path(back.vehicle.path).resolve() == Path(d.vehicle.path).resolve()
    # a preset stays a preset
    assert 'vehicle = "suboff"' in load_design(None).to_toml(path=out)
