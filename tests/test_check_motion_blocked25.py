"""The check judges the obstacles against the line of sight as the motion moves it (check25).

fresh20's pier pile (/work/notes/fresh20, f08): a 0.4 m square pile 3 m from the receiver,
0.25-0.65 m off the start's line of sight; the transmitter sways 0.8 m across it every 20 s.
The run's line of sight was blocked 30.3 % of 60 s, and ``uwoc-mj check`` (even with
``--motion-s 60``) said nothing: its blockage rule tested the start's line only. Now the
motion's own ``los`` (the run's channel: ``mj_ray`` and the bubbles) is judged, and the
obstacles that stand in the moved line are named.
"""

import math

import mujoco
import numpy as np

import uwoc_mj
from uwoc_mj.design import check as C
from uwoc_mj.scenario import from_dict
from uwoc_mj.sim.world import World

PILE = {"position_m": [3.0, 0.45, 3.5], "half_size_m": [0.2, 0.2, 3.5]}
F08 = {
    "name": "f08_pier_pile_20s", "duration_s": 20.0,
    "water": {"preset": "coastal", "surface_z_m": 7.0},
    "transmitter": {"position_m": [6.0, 0.0, 2.0], "optical_power_w": 1.0,
                    "drift": {"kind": "sway", "amplitude_m": [0.0, 0.8, 0.0],
                              "period_s": 20.0}},
    "receiver": {"initial_pan_deg": 3.0},
    "channel": {"model": "physical"},
    "estimator": {"kind": "belief"},
    "obstacles": [PILE],
}


def _with_obstacles(obstacles):
    return {**F08, "obstacles": obstacles}


def _blocked_lines(found):
    return [v for v in found.verdicts if "as the motion moves it" in v.reason]


def test_the_swept_pile_is_warned_with_its_share_index_and_keys():
    found = uwoc_mj.check(F08)
    lines = _blocked_lines(found)
    assert len(lines) == 1, found.verdict_lines()  # before check25: none
    v = lines[0]
    assert v.level == C.WARNING
    assert "obstacles[0]" in v.reason and "obstacles[0]" in v.change
    assert "position_m" in v.change and "transmitter.drift" in v.change
    share = float(v.reason.split("is blocked ")[1].split("%")[0]) / 100
    # The hand calculation: the line from the photodiode (x_p) to the LED (x_l, y(t)) meets
    # the pile's near corner (x 3.2, y 0.25) when y(t) >= 0.25 (x_l - x_p) / (3.2 - x_p);
    # y(t) = A sin(2 pi t / 20) with A the sway the motion made: blocked
    # (pi - 2 asin(threshold / A)) / (2 pi) of a period.
    s = from_dict(F08)
    world = World(s)
    mujoco.mj_forward(world.model, world.data)
    photodiode, led, _, _ = C._start_sight(world)
    m = C.simulate_motion(s, world)
    amplitude = float(np.max(np.abs(m.tx_path_m[:, 1])))
    threshold = 0.25 * (led[0] - photodiode[0]) / (3.2 - photodiode[0])
    hand = (math.pi - 2 * math.asin(threshold / amplitude)) / (2 * math.pi)
    assert abs(share - hand) < 0.01, (share, hand)  # 200 periods: within two of them
    assert share == round(1.0 - float(m.los.mean()), 3)


def test_the_moved_line_against_the_box_agrees_with_mj_ray():
    # The naming's slab test on the start line carried by the hulls (analytic) against the
    # run's own channel's line of sight (MuJoCo's mj_ray), period by period.
    s = from_dict(F08)
    world = World(s)
    mujoco.mj_forward(world.model, world.data)
    sight = C._start_sight(world)
    m = C.simulate_motion(s, world)
    a, b = C._motion_segments(m, sight)
    present, centres = C.obstacle_track(s.obstacles[0], m.t_s)
    hit = present & C._segment_hits_boxes(a, b, centres, np.asarray(PILE["half_size_m"]))
    assert 0.25 < hit.mean() < 0.35
    assert np.mean(hit != ~m.los) <= 0.01


def test_two_piles_either_side_refuse_and_are_both_named():
    # Clear at the start (the sway starts on the line), cut whenever the LED is 0.09 m or more
    # off it: most of the run.
    piles = [{"position_m": [3.0, 0.6, 3.5], "half_size_m": [0.2, 0.55, 3.5]},
             {"position_m": [3.0, -0.6, 3.5], "half_size_m": [0.2, 0.55, 3.5]}]
    found = uwoc_mj.check(_with_obstacles(piles))
    lines = _blocked_lines(found)
    assert len(lines) == 1 and lines[0].level == C.INFEASIBLE, found.verdict_lines()
    assert "obstacles[0]" in lines[0].reason and "obstacles[1]" in lines[0].reason
    assert not found.feasible


def test_a_pile_the_sway_never_reaches_is_silent():
    far = [{"position_m": [3.0, 2.0, 3.5], "half_size_m": [0.2, 0.2, 3.5]}]
    found = uwoc_mj.check(_with_obstacles(far))
    assert not _blocked_lines(found)
    assert found.pointing["line of sight blocked along the motion (gimbals held)"] == "0.0%"


def test_the_start_line_rule_is_not_said_twice():
    # A pile on the start's line all run: the start's verdict alone.
    on_line = [{"position_m": [3.0, 0.0, 3.5], "half_size_m": [0.2, 0.2, 3.5]}]
    found = uwoc_mj.check(_with_obstacles(on_line))
    assert not _blocked_lines(found)
    assert any("blocked at the start" in v.reason for v in found.verdicts)
