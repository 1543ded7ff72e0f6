"""A ninth new user's keys written in the wrong table, or not a key of any table, each refused
with the file, the dotted key and where to write it (exit 2, no traceback, no folder), where
the loader had said only "unknown key" or suggested a near name of the wrong table."""

from __future__ import annotations

import pytest
from helpers import refused as _refused

from uwoc_mj.cli import main
from uwoc_mj.errors import UserInputError
from uwoc_mj.scenario import from_dict


def test_a_beam_key_under_receiver_names_the_transmitter_table(tmp_path, capsys):
    """``[receiver] beam = "gaussian"`` said "receiver.beam: unknown key" and nothing else."""
    err = _refused(tmp_path, capsys, '[receiver]\nbeam = "gaussian"\n')
    assert ("receiver.beam: unknown key; 'beam' is a key of [transmitter] (transmitter.beam): "
            "write it there") in err
    with pytest.raises(UserInputError, match=r"receiver\.divergence_deg: unknown key; "
                       r"'divergence_deg' is a key of \[transmitter\] \(transmitter\."
                       r"divergence_deg, with transmitter\.beam = \"gaussian\"\)"):
        from_dict({"receiver": {"divergence_deg": 1.0}}, "test")


def test_a_key_of_another_table_outweighs_a_near_name_of_its_own(tmp_path, capsys):
    """``[receiver] backlash_deg`` was offered 'receiver.initial_pan_deg', and
    ``[receiver] wavelength_nm`` 'receiver.focal_length_m': near in spelling, wrong in
    meaning, while the exact key sits one table away."""
    err = _refused(tmp_path, capsys, "[receiver]\nbacklash_deg = 0.0\n")
    assert "initial_pan_deg" not in err
    assert ("receiver.backlash_deg: unknown key; 'backlash_deg' is a key of [receiver.gimbal] "
            "(receiver.gimbal.backlash_deg) and of [transmitter.gimbal]") in err
    with pytest.raises(UserInputError, match=r"receiver\.wavelength_nm: unknown key; "
                       r"'wavelength_nm' is a key of \[transmitter\] "
                       r"\(transmitter\.wavelength_nm\): write it there$"):
        from_dict({"receiver": {"wavelength_nm": 450.0}}, "test")
    with pytest.raises(UserInputError, match=r"controller\.search_after_s: unknown key; "
                       r"'search_after_s' is a key of \[estimator\]"):
        from_dict({"controller": {"search_after_s": 1.0}}, "test")
    with pytest.raises(UserInputError, match=r"water\.sunlight: .* \[channel\] "
                       r"\(channel\.sunlight\)"):
        from_dict({"water": {"sunlight": 0.0}}, "test")


def test_a_near_name_of_its_own_table_is_still_offered(tmp_path, capsys):
    with pytest.raises(UserInputError, match=r"did you mean 'transmitter\.divergence_deg'"):
        from_dict({"transmitter": {"divergance_deg": 1.0}}, "test")
    with pytest.raises(UserInputError, match=r"did you mean 'receiver\.gimbal\.backlash_deg'"):
        from_dict({"receiver": {"gimbal": {"backlash": 0.1}}}, "test")


def test_a_key_of_no_table_lists_the_keys_its_table_has(tmp_path, capsys):
    """``[water] turbidity = 2`` said "water.turbidity: unknown key": no name near it, so the
    user was left to find the table's keys in the docs."""
    err = _refused(tmp_path, capsys, "[water]\nturbidity = 2.0\n")
    assert ("water.turbidity: unknown key (the keys of [water]: preset, attenuation_per_m, "
            "diffuse_attenuation_per_m, current_m_s, surface_z_m)") in err
    with pytest.raises(UserInputError, match=r"duplex: unknown key \(the keys of the file's "
                       r"top level: name, duration_s, seed, \[physics\], .*\[link\], "
                       r"\[\[obstacles\]\], \[\[bubble_plumes\]\]\)"):
        from_dict({"duplex": True}, "test")
    with pytest.raises(UserInputError, match=r"transmitter\.estimator: unknown key \(every key "
                       r"of \[transmitter\] is in docs/scenarios\.md"):
        from_dict({"transmitter": {"estimator": {"kind": "belief"}}}, "test")


def test_a_sweep_axis_of_no_table_lists_the_keys_its_table_has(tmp_path, capsys):
    """``--grid water.turbidity=[1,2]``: the same placing for a sweep's grid key."""
    out = tmp_path / "sweep"
    assert main(["sweep", "still_water", "--grid", "water.turbidity=[1,2]", "--seeds", "0",
                 "--controllers", "lqr", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and not out.exists()
    assert "water.turbidity: unknown key (the keys of [water]: preset," in err
    assert main(["sweep", "still_water", "--grid", "receiver.wavelength_nm=[450,520]",
                 "--seeds", "0", "--controllers", "lqr", "--out", str(out)]) == 2
    assert "'wavelength_nm' is a key of [transmitter]" in capsys.readouterr().err
