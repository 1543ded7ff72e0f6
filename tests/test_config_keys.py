"""Scenario keys as a user writes them: one value per key, signed zeros, suggestions."""

import math

import pytest

from uwoc_mj import config
from uwoc_mj.cli import main
from uwoc_mj.errors import UserInputError
from uwoc_mj.scenario import Scenario, from_dict

# Spellings files once used, each refused naming the key and what to write instead.
OLD_SPELLINGS = [
    ({"controller": {"kind": "lqr", "lqr": {"r": 500.0}}}, "controller.lqr",
     'write them in [controller], beside kind = "lqr" (r = 500.0)'),
    ({"receiver": {"optics": "lens", "lens": {"focal_length_m": 0.03}}}, "receiver.lens",
     'write them in [receiver], beside optics = "lens" (focal_length_m = 0.03)'),
    ({"transmitter": {"drift": {"kind": "sway", "sway": {"period_s": 15.0}}}},
     "transmitter.drift.sway",
     'write them in [transmitter.drift], beside kind = "sway" (period_s = 15.0)'),
    ({"controller": {"kind": "lqr", "p": {"gain": [0.2, 0.5]}}}, "controller.p",
     'remove [controller.p], or set controller.kind = "p" and write its keys in [controller]'),
    ({"receiver": {"bare": {"fov_deg": 40.0}, "optics": "lens"}}, "receiver.bare",
     'remove [receiver.bare], or set receiver.optics = "bare"'),
    ({"transmitter": {"drift": "sway"}}, "transmitter.drift",
     'write [transmitter.drift] with kind = "sway"'),
    ({"receiver": {"detector": "apd"}}, "receiver.detector",
     'write [receiver.detector] with kind = "apd"'),
    ({"channel": {"led_power_w": 0.2}}, "channel.led_power_w",
     "write transmitter.optical_power_w"),
    ({"metrics": {"link_threshold_v": 0.5}}, "metrics.link_threshold_v",
     "write metrics.in_view_sigmas"),
    # a key of another kind, at its default, as resolved files of old versions listed them
    ({"receiver": {"optics": "lens", "fov_deg": 60.0}}, "receiver.fov_deg",
     'expected only with receiver.optics = "bare"'),
    ({"channel": {"model": "physical", "noise_variance": 0.001}}, "channel.noise_variance",
     'expected only with channel.model = "paper"'),
]


@pytest.mark.parametrize(("table", "key", "instead"), OLD_SPELLINGS)
def test_an_old_spelling_is_refused_naming_the_key_and_what_to_write(table, key, instead):
    with pytest.raises(UserInputError) as error:
        from_dict(table, "s.toml")
    text = str(error.value)
    assert text.startswith(f"s.toml: {key}: "), text
    assert instead in text, text


def test_an_old_resolved_scenario_exits_2_naming_the_file_key_and_replacement(tmp_path,
                                                                                capsys):
    path = tmp_path / "scenario.toml"
    path.write_text('duration_s = 0.5\n[controller]\nkind = "lqr"\nperiod_s = 0.1\n'
                    '[controller.lqr]\nq_diag = [30.0, 1.0]\nr = 1000.0\n')
    assert main(["run", str(path), "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert f"{path}: controller.lqr: " in err
    assert 'write them in [controller], beside kind = "lqr" (q_diag = [30.0, 1.0], r = 1000.0)' \
        in err
    assert "Traceback" not in err
    assert not (tmp_path / "r").exists()


def test_the_new_spelling_reads_what_the_old_one_meant():
    flat = from_dict({"controller": {"kind": "lqr", "q_diag": [30.0, 1.0], "r": 1000.0}})
    assert flat.controller.q_diag == (30.0, 1.0) and flat.controller.r == 1000.0
    assert from_dict({"transmitter": {"drift": {"kind": "sway"}}}).transmitter.drift.kind == \
        "sway"


def _float_leaves_from_zero():
    """Every float key (or array of floats) whose range starts at 0 inclusive."""
    out = []
    for leaf in config.leaves(Scenario):
        if leaf.meta.get("lo") == 0.0 and not leaf.meta.get("lo_open"):
            out.append(leaf)
    return out


def test_negative_zero_is_read_as_zero_everywhere():
    """-0.0 passes a range of [0, ...] and must not carry its sign past the check."""
    assert config.convert(-0.0, float, "k", "f", {"lo": 0.0}) == 0.0
    assert math.copysign(1.0, config.convert(-0.0, float, "k", "f", {"lo": 0.0})) == 1.0
    pair = config.convert([-0.0, -0.0], tuple[float, float], "k", "f", {"lo": 0.0})
    assert [math.copysign(1.0, v) for v in pair] == [1.0, 1.0]
    assert _float_leaves_from_zero()  # the range validator serves many keys


def test_bubble_spread_of_negative_zero_runs(tmp_path, capsys):
    """[[bubble_plumes]] spread_m_s = -0.0 crashed numpy (scale < 0) after the range check."""
    path = tmp_path / "s.toml"
    path.write_text("duration_s = 0.5\n[[bubble_plumes]]\nspread_m_s = -0.0\n")
    scenario = from_dict({"bubble_plumes": [{"spread_m_s": -0.0}]})
    assert math.copysign(1.0, scenario.bubble_plumes[0].spread_m_s) == 1.0
    assert main(["run", str(path), "--out", str(tmp_path / "r")]) == 0


@pytest.mark.parametrize(("table", "suggested"), [
    ({"transmitter": {"divergance_deg": 1.0}}, "'transmitter.divergence_deg', a key of "
                                                'transmitter.beam = "gaussian"'),
    ({"transmitter": {"beam": "gaussian", "divergance_deg": 1.0}},
     "'transmitter.divergence_deg'?"),
    ({"receiver": {"focal_length": 0.03}}, "'receiver.focal_length_m', a key of "
                                            'receiver.optics = "lens" or "quadrant"'),
    ({"transmitter": {"drift": {"waypoint_m": [[1.0, 0.0, 0.0]]}}},
     "'transmitter.drift.waypoints_m', a key of transmitter.drift.kind = \"path\""),
    ({"controller": {"q_diagg": [1.0, 1.0]}}, "'controller.q_diag'?"),
    ({"nmae": "x"}, "'name'?"),
])
def test_a_misspelt_key_suggests_the_nearest_key_of_any_kind(table, suggested):
    with pytest.raises(UserInputError, match="did you mean") as error:
        from_dict(table, "s.toml")
    assert suggested in str(error.value)


def test_the_suggestion_is_the_fewest_edits_away():
    assert config.edit_distance("divergance_deg", "divergence_deg") == 1
    assert config.edit_distance("", "abc") == 3 and config.edit_distance("kitten", "sitting") == 3
    hint = config._did_you_mean("divergance_deg", ["half_power_angle_deg", "divergence_deg"])
    assert "'divergence_deg'" in hint
