"""The design check on a kind that learns the aligned level once (``learns_level_once``:
the paper and target-motion trackers) on a docking approach: a warning where the aligned
level along the motion changes by more than ``LEVEL_FOLLOW_RATIO`` (docs/design.md, "The
paper's filter on a docking approach"), none for a kind that follows it, none for a small
change."""

from __future__ import annotations

import re

import numpy as np
import pytest

from uwoc_mj.design.check import LEVEL_FOLLOW_RATIO, check, level_fall_ratio
from uwoc_mj.runner import Run
from uwoc_mj.scenario import STILL_GIMBAL, from_dict
from uwoc_mj.tracking.trackers import TRACKERS

DURATION_S = 30.0


def _approach(end_m: float, kind: str = "paper", axes: int = 1, start_m: float = 20.0):
    """s02 of docs/trackers.md's fresh16 (an APD at night in clear ocean) closing from
    ``start_m`` (20 m) to ``end_m`` over the run (receding when ``end_m`` is the farther)."""
    receiver = {"initial_pan_deg": 3.0, "detector": {"kind": "apd"}}
    if axes == 2:
        receiver |= {"axes": ["pan", "tilt"], "initial_tilt_deg": -2.0}
    table = {
        "name": "dock", "duration_s": DURATION_S,
        "water": {"preset": "clear_ocean"},
        "transmitter": {"position_m": [start_m, 0.0, 2.0], "optical_power_w": 0.5,
                        "drift": {"kind": "path", "waypoints_m": [[end_m, 0.0, 2.0]],
                                  "speed_m_s": abs(start_m - end_m) / DURATION_S,
                                  "loop": False}},
        "receiver": receiver,
        "channel": {"model": "physical", "sunlight": 0.0},
        "estimator": {"kind": kind},
    }
    return from_dict(table, "<dock>")


def _level_lines(result, word: str = "rises") -> list[str]:
    return [line for line in result.verdict_lines() if f"aligned level {word}" in line]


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



FALL_KEY = "aligned level along the motion, largest fall from first light (x)"


@pytest.mark.parametrize(("start_m", "kind", "axes", "warned"), [
    (15.0, "target_motion", 2, True),   # 3.79x: its RMS 17.0 and 16.4 deg (seeds 0, 1),
    (16.0, "target_motion", 2, False),  # 2.87x: 2.03, 2.84 deg; the still gimbal's 3.01
    (14.2, "paper", 2, True),           # 4.78x: the paper tracker lost the light (18 % in view)
    (16.0, "paper", 2, False),          # 2.87x: 1.76, 1.97 deg
    (10.0, "paper", 1, True),           # 18.2x on one axis: 3.55, 3.56 deg, worse than still
    (14.2, "paper", 1, False),          # 4.78x on one axis: 2.06, 1.89 deg
])
def test_a_falling_level_is_judged_by_the_kinds_measured_ratio(start_m, kind, axes, warned):
    """A receding transmitter (docs/design.md, "A falling level, judged"): a warning where
    the runs had the kind worse than the still gimbal, naming the ratio, the threshold and
    circular_scan; none short of it. The ratio is the still gimbal's own trace's x1 at the
    start over its least (independent of the check's code)."""
    s = _approach(20.0, kind, axes, start_m=start_m)
    result = check(s)
    lines = _level_lines(result, "falls")
    assert _level_lines(result) == []  # nothing rises
    x1 = np.asarray(Run(s.with_(STILL_GIMBAL)).simulate().column("x1"))
    assert result.pointing[FALL_KEY] == pytest.approx(x1[0] / x1.min(), rel=1e-3)
    most = level_fall_ratio(kind, axes)
    assert (result.pointing[FALL_KEY] > most) == warned
    if not warned:
        assert lines == [], result.verdict_lines()
        return
    assert len(lines) == 1 and lines[0].startswith("WARNING"), result.verdict_lines()
    assert f"at most {most:g}x" in lines[0]
    assert 'estimator.kind = "circular_scan"' in lines[0]
    assert float(re.search(r"falls ([0-9.]+)x", lines[0]).group(1)) > most


def test_a_kind_that_follows_the_level_is_not_warned_of_a_fall():
    result = check(_approach(20.0, "circular_scan", 2, start_m=10.0))
    assert _level_lines(result, "falls") == []


@pytest.fixture()
def users_paper():
    """A user's kind built on the paper tracker, and one learning the level once written
    from scratch on the target-motion tracker's class but saying nothing of a fall."""
    from dataclasses import dataclass

    from uwoc_mj.tracking.paper_tracker import PaperTracker

    class UsersPaper(PaperTracker):
        """The paper tracker under a user's name."""

        @dataclass(frozen=True)
        class Config(PaperTracker.Config):
            pass

    TRACKERS.register("users_paper")(UsersPaper)
    yield UsersPaper
    TRACKERS.unregister("users_paper")


def test_the_fall_a_kind_holds_is_its_class_attribute_reached_through_the_registry(users_paper):
    """check24: the ratio is the tracker class's ``level_fall_ratio`` (the contract's), not a
    table keyed by the kind's name: a user's kind built on the paper's is judged as it (its
    15x on one axis, where the name table gave it the default 3x), a kind that says nothing
    takes ``LEVEL_FALL_DEFAULT``."""
    from uwoc_mj.design.check import LEVEL_FALL_DEFAULT
    from uwoc_mj.tracking.paper_tracker import PaperTracker
    from uwoc_mj.tracking.registry import TrackerContract

    assert "level_fall_ratio" in TrackerContract.__optional__
    assert level_fall_ratio("users_paper", 1) == level_fall_ratio("paper", 1) == 15.0
    assert level_fall_ratio(users_paper, 2) == PaperTracker.level_fall_ratio[1] == 3.0
    assert not hasattr(TRACKERS["target_motion"], "level_fall_ratio")
    assert level_fall_ratio("target_motion", 1) == LEVEL_FALL_DEFAULT
    # The verdict itself: 4.78x on one axis (the paper tracker kept the light: no warning at
    # its 15x) is not warned for the user's kind either; at the default 3x it would be.
    result = check(_approach(20.0, "users_paper", 1, start_m=14.2))
    assert result.pointing[FALL_KEY] > LEVEL_FALL_DEFAULT
    assert _level_lines(result, "falls") == [], result.verdict_lines()
