"""Designs: derived quantities against closed forms, the key registry, errors."""

import math

import numpy as np
import pytest

import caudal


def test_caudal_fin_planform_follows_its_closed_forms():
    fin = caudal.Design.builtin().inspect()["caudal_fin"]
    b, ar, lam, le = fin["span_m"], fin["aspect_ratio"], fin["taper"], fin["sweep_le_deg"]
    # A straight-tapered planform of span b, aspect ratio b²/S and taper λ.
    area = b * b / ar
    root = 2 * area / (b * (1 + lam))
    assert fin["area_m2"] == pytest.approx(area, rel=1e-12)
    assert fin["root_chord_m"] == pytest.approx(root, rel=1e-12)
    assert fin["tip_chord_m"] == pytest.approx(lam * root, rel=1e-12)
    assert fin["mac_m"] == pytest.approx(
        2 / 3 * root * (1 + lam + lam * lam) / (1 + lam), rel=1e-12
    )
    assert fin["mac_span_station_m"] == pytest.approx(
        b / 6 * (1 + 2 * lam) / (1 + lam), rel=1e-12
    )
    half = math.atan(math.tan(math.radians(le)) - 2 / ar * (1 - lam) / (1 + lam))
    assert fin["sweep_half_chord_deg"] == pytest.approx(math.degrees(half), rel=1e-12)
    # Küchemann's lift slope of a swept wing from the section's 2π (thesis eq. 3.33).
    k = 2 * math.pi * math.cos(half) / (math.pi * ar)
    a = 2 * math.pi * math.cos(half) / (math.sqrt(1 + k * k) + k)
    assert fin["lift_slope_per_rad"] == pytest.approx(a, rel=1e-12)


def test_added_mass_of_the_equivalent_spheroid_is_lambs():
    i = caudal.Design.builtin().inspect()
    a, b = i["equivalent_spheroid_m"]
    e = math.sqrt(1 - (b / a) ** 2)
    log = math.log((1 + e) / (1 - e))
    alpha = 2 * (1 - e * e) / e**3 * (0.5 * log - e)
    beta = 1 / (e * e) - (1 - e * e) / (2 * e**3) * log
    k1 = alpha / (2 - alpha)
    k2 = beta / (2 - beta)
    got = i["lamb_k1_k2_kprime"]
    assert got[0] == pytest.approx(k1, rel=1e-9)
    assert got[1] == pytest.approx(k2, rel=1e-9)
    # Surge added mass: k1 times the displaced mass of the hull.
    assert i["added_mass"][0][0] == pytest.approx(k1 * i["displaced_mass_kg"], rel=1e-9)


def test_replace_goes_through_the_key_registry():
    d = caudal.Design.builtin("mcmastercarp")
    e = d.replace(**{"caudal_fin.aspect_ratio": 9.0, "tail.freq_hz": 1.2})
    assert e["caudal_fin.aspect_ratio"] == 9.0
    assert e["tail.freq_hz"] == 1.2
    assert d["caudal_fin.aspect_ratio"] == 7.2, "replace returns a copy"
    fin = e.inspect()["caudal_fin"]
    assert fin["area_m2"] == pytest.approx(fin["span_m"] ** 2 / 9.0, rel=1e-12)


def test_keys_list_every_key_with_its_unit_bounds_and_default():
    keys = {k["key"]: k for k in caudal.keys()}
    ar = keys["caudal_fin.aspect_ratio"]
    assert ar["unit"] == "1" and ar["default"] == 7.2 and ar["lower"] < 7.2 < ar["upper"]
    d = caudal.Design.builtin()
    for name, k in keys.items():
        if k["default_source"] == "builtin:mcmastercarp":
            assert d[name] == k["default"], name


def test_an_unknown_key_raises_key_error_with_the_nearest_key():
    with pytest.raises(KeyError, match="did you mean `caudal_fin.aspect_ratio`"):
        caudal.Design.builtin().replace(**{"caudal_fin.aspect_ration": 9.0})
    with pytest.raises(KeyError):
        caudal.Design.builtin()["no.such.key"]


def test_a_value_outside_its_bounds_raises_value_error_naming_the_key():
    with pytest.raises(ValueError, match=r"caudal_fin.aspect_ratio.*-3"):
        caudal.Design.builtin().replace(**{"caudal_fin.aspect_ratio": -3.0})


def test_a_design_round_trips_through_its_toml(tmp_path):
    d = caudal.Design.builtin().replace(**{"drag.axial_scale": 1.3})
    path = tmp_path / "d.toml"
    path.write_text(d.to_toml())
    assert caudal.Design.load(path) == d
    assert caudal.Design.from_toml(d.to_toml()) == d


def test_a_bad_design_file_is_named_with_its_line(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('format = "caudal-design/1"\nname = "x"\n[caudal_fin\n')
    with pytest.raises(caudal.CaudalError) as e:
        caudal.Design.load(path)
    assert "bad.toml" in str(e.value) and "line 3" in str(e.value)
    with pytest.raises(FileNotFoundError, match="no-such.toml"):
        caudal.Design.load(tmp_path / "no-such.toml")


def test_a_partial_design_states_only_what_differs(tmp_path):
    path = tmp_path / "partial.toml"
    path.write_text(
        'format = "caudal-design/1"\nname = "bigger-fin"\nbase = "builtin:mcmastercarp"\n'
        "[caudal_fin]\naspect_ratio = 9.5\n"
    )
    d = caudal.Design.load(path)
    assert d["caudal_fin.aspect_ratio"] == 9.5
    assert d["caudal_fin.span_m"] == caudal.Design.builtin()["caudal_fin.span_m"]
    assert np.isfinite(d.inspect()["mass_kg"])
