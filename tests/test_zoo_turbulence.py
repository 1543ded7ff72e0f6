"""benchmarks/zoo_turbulence.py: the pointing loss at the gimbal's axis, and which stage a
period out of view (with the still gimbal in view) is counted against."""

import math
from pathlib import Path

import numpy as np
import pytest

import uwoc_mj
from uwoc_mj.scenario import load
from uwoc_mj.sim.hardware import build_link

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def tool(load_benchmark):
    return load_benchmark("zoo_turbulence")


def test_the_axis_loss_is_the_channels_pointing_loss_at_the_same_angle(tool):
    # The channel's loss comes from the ray to the LED in the photodiode's frame; the tool's
    # from the off-axis angle alone. Fed the channel's own off-axis angle (scan included)
    # they agree over a run of the defocused lens that crosses its slope.
    run = uwoc_mj.simulate(ROOT / "scenarios" / "belief_lens.toml",
                           overrides={"duration_s": 2.0})
    trace = run.trace
    loss = tool.axis_loss_db(build_link(run.scenario).optics,
                             np.degrees(trace["off_axis_rad"]))
    assert trace["pointing_loss_db"].max() > 1.0
    assert np.max(np.abs(loss - trace["pointing_loss_db"])) < 1e-9


def test_the_bare_photodiodes_axis_loss_is_its_cosine_inside_the_stop(tool):
    s = load(ROOT / "scenarios" / "default.toml")
    optics = build_link(s).optics
    assert s.receiver.optics.fov_deg == 60.0  # the bare photodiode, a 30 deg half field
    loss = tool.axis_loss_db(optics, np.array([0.0, 20.0, 29.0, 31.0]))
    by_hand = [0.0, -10 * math.log10(math.cos(math.radians(20.0))),
               -10 * math.log10(math.cos(math.radians(29.0))), 60.0]  # 30 deg stop, 60 dB cap
    assert loss == pytest.approx(by_hand, abs=1e-12)


def test_a_lost_period_is_counted_against_acquisition_the_gimbal_or_the_scan(tool):
    level = tool.zoo.IN_VIEW_LOSS_DB
    lock_state = np.array([3.0, 2.0, 0.0, 0.0, 0.0, 1.0, 0.0])
    axis_loss = np.array([0.0, 0.0, level, level - 1e-9, 0.0, 30.0, 60.0])
    seen = np.array([False, False, False, False, True, False, False])
    still_seen = np.array([True, True, True, True, True, True, False])
    # fitting, searching: acquisition; the axis at the level: the gimbal; the axis inside and
    # the detector out: the scan; a coast with the axis out: the gimbal; the still gimbal out
    # too: not counted.
    assert tool.stage_of(lock_state, axis_loss, seen, still_seen) == {
        "acquisition": 2, "gimbal": 2, "scan": 1}


def test_the_2026_report_half_is_not_run(tool):
    with pytest.raises(SystemExit, match="only --half tune"):
        tool.chosen_cases(2026, "all", None)


def test_the_acquisition_stages_are_the_supervisors_search_and_fit(tool):
    """The tool counts against acquisition the periods whose ``lock_state`` is the
    supervisor's SEARCH or FIT, and nothing else (TRACK, COAST)."""
    from uwoc_mj.tracking.supervisor import COAST, FIT, SEARCH, TRACK

    lock_state = np.array([TRACK, COAST, SEARCH, FIT], dtype=float)
    lost = np.zeros(4, dtype=bool)
    stages = tool.stage_of(lock_state, np.zeros(4), lost, ~lost)
    assert stages == {"acquisition": 2, "gimbal": 0, "scan": 2}
    assert sorted(tool.ACQUISITION_STATES) == sorted(float(c) for c in (SEARCH, FIT))
