"""A nineteenth new user's round (an ocean-AUV researcher's links): what it found wrong.

An AUV hovering straight above a seabed node (the transmitter at the receiver's x and y, 10 m
up) ran without a word: the receiver's tilt joint has stops at +-1.5 rad (85.9 deg), so the
gimbal started against its stop, 4 deg off the line of sight, and the pan misalignment, the
azimuth of a line of sight straight above the pan axis, flipped by 180 deg on millimetres of
the hull's motion: the run reported phi 174 deg RMS ("never settled", "the estimate diverged
unnoticed") while the light was in view 100 % of the time. A start beyond the stops (the line
of sight's elevation plus ``receiver.initial_tilt_deg``) is refused now, naming the file and
the keys.

A docking path whose last waypoint is the receiver itself drove the transmitter's hull into
the receiver and the run stopped with "the physics is unstable (a smaller physics.timestep_s
helps)", which it does not: a path that passes within 0.5 m of the receiver (the robots'
distance the start must keep) is refused now, naming the waypoint."""

from __future__ import annotations

import math
import subprocess
import sys

import mujoco
import pytest

from uwoc_mj.errors import UserInputError
from uwoc_mj.scenario import TILT_STOPS_DEG, from_dict
from uwoc_mj.sim.world import World

ABOVE = {"name": "auv_above_node", "duration_s": 1.0, "water": {"surface_z_m": 20.0},
         "transmitter": {"position_m": [0.0, 0.0, 12.0]}}


def test_the_loaders_stops_are_the_models_tilt_range():
    world = World(from_dict({"name": "stops", "duration_s": 0.2}))
    joint = mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_JOINT, "rx_tilt")
    assert tuple(math.degrees(v) for v in world.model.jnt_range[joint]) == TILT_STOPS_DEG


def test_a_transmitter_straight_above_the_receiver_is_refused_naming_the_key():
    with pytest.raises(UserInputError, match=r"<t>: transmitter.position_m: .* 90.0 deg above "
                       r".* stops at -85.9 to 85.9 deg"):
        from_dict(ABOVE, "<t>")


def test_an_initial_tilt_that_turns_the_gimbal_past_its_stop_is_refused():
    table = {"name": "tilted", "transmitter": {"position_m": [5.0, 0.0, 7.0]},
             "receiver": {"initial_tilt_deg": 60.0}}
    with pytest.raises(UserInputError, match=r"45.0 deg above .*initial_tilt_deg = 60 on top "
                       r"\(tilt 105.0 deg\)"):
        from_dict(table, "<t>")


def test_a_steep_link_within_the_stops_runs_and_its_pan_error_means_something():
    """80 deg up (within the 85.9 deg stops): the gimbal starts on the line of sight and the
    pan misalignment stays small, as the off-axis angle does."""
    import uwoc_mj

    steep = {**ABOVE, "name": "steep", "transmitter": {
        "position_m": [10.0 / math.tan(math.radians(80.0)), 0.0, 12.0]}}
    result = uwoc_mj.simulate(steep)
    assert abs(result.trace["tilt_rad"][0]) < 1e-3  # on the line of sight at the start
    assert max(abs(result.trace["phi_rad"])) < math.radians(10.0)


def test_the_world_refuses_a_start_beyond_the_stops_the_loader_let_through(monkeypatch):
    """The loader judges from the positions; the world, from the sites and the compiled
    range, refuses what would still start against a stop."""
    import uwoc_mj.scenario as sc

    monkeypatch.setattr(sc, "TILT_STOPS_DEG", (-90.0, 90.0))
    monkeypatch.setattr(sc.tilt_beyond_stop, "__defaults__", ((-90.0, 90.0),))
    scenario = from_dict({**ABOVE, "transmitter": {"position_m": [0.0, 0.0, 12.0]}})
    with pytest.raises(UserInputError, match="beyond its tilt joint's stops at -85.9"):
        World(scenario)


def test_the_cli_refuses_it_with_the_file_and_exit_2(tmp_path):
    path = tmp_path / "above.toml"
    path.write_text('name = "above"\n[water]\nsurface_z_m = 20.0\n'
                    '[transmitter]\nposition_m = [0.0, 0.0, 12.0]\n')
    done = subprocess.run([sys.executable, "-m", "uwoc_mj", "check", str(path)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 2
    assert f"{path}: transmitter.position_m:" in done.stderr
    assert "Traceback" not in done.stderr


DOCK = {"name": "dock_into_receiver", "duration_s": 1.0,
        "transmitter": {"position_m": [10.0, 0.0, 2.0],
                        "drift": {"kind": "path", "waypoints_m": [[0.0, 0.0, 2.0]],
                                  "loop": False}}}


def test_a_path_into_the_receiver_is_refused_naming_the_leg():
    with pytest.raises(UserInputError, match=r"<t>: transmitter.drift.waypoints_m: the path "
                       r"from transmitter.position_m to transmitter.drift.waypoints_m\[0\] "
                       r"passes 0.000 m from receiver.position_m: expected at least 0.5 m"):
        from_dict(DOCK, "<t>")


def test_a_leg_past_the_receiver_and_the_loop_back_are_judged_too():
    beside = {**DOCK, "transmitter": {"position_m": [10.0, 0.0, 2.0], "drift": {
        "kind": "path", "waypoints_m": [[5.0, 0.3, 2.0], [-5.0, 0.3, 2.0]], "loop": False}}}
    with pytest.raises(UserInputError, match=r"from transmitter.drift.waypoints_m\[0\] to "
                       r"transmitter.drift.waypoints_m\[1\] passes 0.3"):
        from_dict(beside, "<t>")
    back = {**DOCK, "transmitter": {"position_m": [5.0, 0.0, 2.0], "drift": {
        "kind": "path", "waypoints_m": [[-5.0, 3.0, 2.0], [-5.0, 0.0, 2.0]], "loop": True}}}
    with pytest.raises(UserInputError, match=r"to the start \(transmitter.drift.loop = true\) "
                       r"passes 0.000 m"):
        from_dict(back, "<t>")


def test_a_docking_approach_that_ends_short_of_the_receiver_runs():
    short = {**DOCK, "transmitter": {"position_m": [10.0, 0.0, 2.0], "drift": {
        "kind": "path", "waypoints_m": [[1.5, 0.0, 2.0]], "loop": False}}}
    assert from_dict(short).transmitter.drift.waypoints_m[0] == (1.5, 0.0, 2.0)


@pytest.mark.parametrize("table, hint", [
    ({"transmitter": {"optical_power_w": "200 mW"}},
     '"200 mW" (the unit is in the key\'s name, W: write 0.2 for 200 mW)'),
    ({"transmitter": {"wavelength_nm": "0.45 um"}}, "nm: write 450 for 0.45 um"),
    ({"channel": {"bit_rate_bps": "1 Mb/s"}}, "b/s: write 1e+06 for 1 Mb/s"),
    ({"controller": {"period_s": "200 ms"}}, "s: write 0.2 for 200 ms"),
    ({"water": {"attenuation_per_m": "0.15 /m"}}, "/m: write 0.15 for 0.15 /m"),
    ({"transmitter": {"drift": {"kind": "sway", "stiffness_n_m": "60 N/m"}}},
     "N/m: write 60 for 60 N/m"),
    ({"transmitter": {"position_m": ["5 m", 0.0, 2.0]}}, "m: write 5 for 5 m"),
    ({"transmitter": {"half_power_angle_deg": "30 degrees"}},
     "deg: write the number alone)"),
    ({"transmitter": {"optical_power_w": "0.2"}}, '"0.2" (write the number without quotes: 0.2)'),
])
def test_a_number_written_as_a_string_with_its_unit_is_told_what_to_write(table, hint):
    """The misuse's message names the key's unit and the number to write in it (before:
    only 'expected a number, got "200 mW"')."""
    with pytest.raises(UserInputError) as error:
        from_dict({"name": "units", **table}, "<t>")
    assert "expected a number, got" in str(error.value) and str(error.value).endswith(
        hint if hint.endswith(")") else hint + ")"), str(error.value)


def test_a_word_gets_no_hint():
    with pytest.raises(UserInputError) as error:
        from_dict({"transmitter": {"optical_power_w": "five"}}, "<t>")
    assert str(error.value) == '<t>: transmitter.optical_power_w: expected a number, got "five"'


def test_a_gymnasium_start_drawn_past_the_tilt_stop_is_refused_in_the_loaders_words():
    """The environment's fast start (``env._started``) checks what the loader checks of the
    keys it draws, the tilt stops too, and leaves the rest to ``with_dotted``."""
    import gymnasium as gym

    steep = {"name": "steep_env", "duration_s": 1.0, "water": {"surface_z_m": 20.0},
             "transmitter": {"position_m": [10.0 / math.tan(math.radians(80.0)), 0.0, 12.0]},
             "receiver": {"axes": ["pan", "tilt"]}}
    env = gym.make("uwoc_mj/Align-v1", scenario=steep, duration_s=1.0)
    try:
        still = [0.0, 0.0, 0.0]  # the transmitter where the file puts it, 80 deg up
        env.reset(seed=0, options={"start_error_deg": [0.0, 1.0], "tx_offset_m": still})
        with pytest.raises(UserInputError, match=r"AlignEnv.reset \(the episode's start\): "
                           r"transmitter.position_m: .* and receiver.initial_tilt_deg = 10 on "
                           r"top \(tilt 90.0 deg\), beyond its tilt joint's stops"):
            env.reset(seed=0, options={"start_error_deg": [0.0, 10.0], "tx_offset_m": still})
    finally:
        env.close()
