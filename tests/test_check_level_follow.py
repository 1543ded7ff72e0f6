"""The design check on a kind that learns the aligned level once (``learns_level_once``:
the paper and target-motion trackers) on a docking approach: a warning where the aligned
level along the motion changes by more than ``LEVEL_FOLLOW_RATIO`` (docs/design.md, "The
paper's filter on a docking approach"), none for a kind that follows it, none for a small
change."""

from __future__ import annotations

import re

import numpy as np
import pytest

from uwoc_mj.design.check import LEVEL_FOLLOW_RATIO, check
from uwoc_mj.runner import Run
from uwoc_mj.scenario import STILL_GIMBAL, from_dict
from uwoc_mj.tracking.trackers import TRACKERS

DURATION_S = 30.0


def _approach(end_m: float, kind: str = "paper", axes: int = 1):
    """s02 of docs/trackers.md's fresh16 (an APD at night in clear ocean) closing from 20 m
    to ``end_m`` over the run."""
    receiver = {"initial_pan_deg": 3.0, "detector": {"kind": "apd"}}
    if axes == 2:
        receiver |= {"axes": ["pan", "tilt"], "initial_tilt_deg": -2.0}
    table = {
        "name": "dock", "duration_s": DURATION_S,
        "water": {"preset": "clear_ocean"},
        "transmitter": {"position_m": [20.0, 0.0, 2.0], "optical_power_w": 0.5,
                        "drift": {"kind": "path", "waypoints_m": [[end_m, 0.0, 2.0]],
                                  "speed_m_s": (20.0 - end_m) / DURATION_S, "loop": False}},
        "receiver": receiver,
        "channel": {"model": "physical", "sunlight": 0.0},
        "estimator": {"kind": kind},
    }
    return from_dict(table, "<dock>")


def _level_lines(result) -> list[str]:
    return [line for line in result.verdict_lines() if "aligned level rises" in line]


@pytest.fixture(scope="module")
def closing():
    s = _approach(10.0)
    return s, check(s)


def test_the_paper_filter_on_a_closing_approach_is_warned_before_the_run(closing):
    _, result = closing
    lines = _level_lines(result)
    assert len(lines) == 1, result.verdict_lines()
    line = lines[0]
    assert line.startswith("WARNING"), line
    assert "estimator.q_diag[0] = 0.0001 V^2" in line
    assert 'estimator.kind = "circular_scan"' in line
    ratio = float(re.search(r"rises ([0-9.]+)x", line).group(1))
    assert ratio > LEVEL_FOLLOW_RATIO


def test_the_ratio_is_the_still_gimbals_trace(closing):
    """Independent of the check's code: the run's own trace with the gimbal still, x1 at
    its largest over x1 at the start (the light in view from the start, the level rising)."""
    s, result = closing
    x1 = np.asarray(Run(s.with_(STILL_GIMBAL)).simulate().column("x1"))
    key = "aligned level along the motion, largest rise from first light (x)"
    assert result.pointing[key] == pytest.approx(x1.max() / x1[0], rel=1e-3)


def test_a_kind_that_follows_the_level_is_not_warned():
    assert not getattr(TRACKERS["circular_scan"], "learns_level_once", False)
    assert _level_lines(check(_approach(10.0, "circular_scan"))) == []


def test_a_small_change_is_not_warned():
    result = check(_approach(18.0))  # the level ~1.7x
    assert _level_lines(result) == [], result.verdict_lines()


def test_a_falling_level_is_not_judged():
    """A receding transmitter (10 m out to 20 m): not calibrated, no warning (docs/design.md)."""
    s = _approach(10.0).with_({"transmitter.position_m": [10.0, 0.0, 2.0],
                               "transmitter.drift.waypoints_m": [[20.0, 0.0, 2.0]]})
    result = check(s)
    assert result.pointing["aligned level along the motion, largest rise from first light "
                           "(x)"] < 1.01  # it falls from the start
    assert _level_lines(result) == []


def test_two_axes_are_warned_too():
    assert len(_level_lines(check(_approach(10.0, axes=2)))) == 1


def test_which_kinds_learn_the_level_once():
    learns = {name for name in ("paper", "target_motion", "circular_scan", "belief",
                                "quadrant", "still")
              if getattr(TRACKERS[name], "learns_level_once", False)}
    assert learns == {"paper", "target_motion"}
