"""``water.preset`` written as a Jerlov type (check22, 25 Dec 2026): the presets are measured
waters (docs/optics.md), and the docs list the Jerlov type nearest each; a user who meant
Jerlov's oceanic type III wrote "3" and was told only the four names. Now refused (exit 2),
naming the file, the key, the accepted values and what the type's K_d is nearest."""

import pytest
from helpers import refused

from uwoc_mj.optics import seawater, spectra


@pytest.mark.parametrize("written, types", [
    ("3", ["3", "III"]), ("III", ["III"]), ("iii", ["III"]), ("type 3C", ["3"]),
    ("Jerlov II", ["II"]), ("9", ["9"]), ("IB", ["IB"]), ("1", ["1", "I"]), ("2", ["II"]),
    ("coastal", []), ("4", []), ("harbour", [])])
def test_a_jerlov_type_is_recognised_as_users_write_it(written, types):
    assert seawater.jerlov_types(written) == types


def test_the_hint_gives_the_types_kd_and_the_nearest_preset_by_hand():
    """Jerlov (1976) Table XXVII at 525 nm: oceanic III 0.116 /m, coastal 3 0.20 /m; the
    presets' K_d there (Lee et al. 2005 on their own water): clear_ocean 0.0538, coastal 0.200.
    III is nearer coastal in ratio (ln(0.200/0.116) = 0.545 < ln(0.116/0.0538) = 0.768)."""
    kd_iii = dict(map(tuple, spectra.JERLOV_1976_KD["III"]))[525.0]
    assert kd_iii == 0.116
    hint = seawater.jerlov_hint("III")
    assert "oceanic type III has K_d 0.116 /m at 525 nm, nearest 'coastal' (0.2 /m)" in hint
    assert "water.attenuation_per_m" in hint and "water.diffuse_attenuation_per_m" in hint
    assert "nearest 'clear_ocean'" in seawater.jerlov_hint("II")  # 0.076: ln 0.345 vs 0.97
    assert seawater.jerlov_hint("coastl") == ""


def test_water_preset_3_is_refused_with_the_key_the_values_and_the_types(tmp_path, capsys):
    err = refused(tmp_path, capsys, '[water]\npreset = "3"\n')
    assert "water.preset: expected one of 'pure_sea', 'clear_ocean', 'coastal', " \
           "'turbid_harbor', got '3'" in err
    assert "coastal type 3C" in err and "oceanic type III" in err
    # a misspelling keeps its own hint
    err = refused(tmp_path, capsys, '[water]\npreset = "coastl"\n')
    assert "(did you mean 'coastal'?)" in err and "Jerlov" not in err
