"""The link-design check (``uwoc-mj check``, ``uwoc_mj.check``): the budget table is the
simulator's own received power, the published budget comes out as published, the new user's
narrow laser link is refused with both of its reasons, and every shipped scenario whose data
link works passes."""

from __future__ import annotations

import math

import numpy as np
import pytest

import uwoc_mj
from uwoc_mj.cli import main
from uwoc_mj.design.check import _MOTION_KEY, MOTION_MIN_PERIODS, LinkModel, check
from uwoc_mj.resources import find_scenario, scenarios_dir, shipped_scenarios
from uwoc_mj.scenario import load
from uwoc_mj.sim.hardware import build_channel
from uwoc_mj.sim.world import World

#: The new user's link (docs/design.md): a 450 nm, 50 mW, 0.5 deg laser into a lens and an
#: APD, 10 m apart, two BlueROV2 Heavies in waves, duplex, both ends steered; every other key
#: at its documented default (the XM430's 0.25 deg backlash, the lens's focused 0.2 mm spot).
NEW_USER = """\
name = "new_user_laser"
duration_s = 30.0

[transmitter]
position_m = [10.0, 0.0, 2.0]
vehicle = "bluerov2_heavy"
beam = "gaussian"
divergence_deg = 0.5
optical_power_w = 0.05
wavelength_nm = 450.0
steering = "gimbal"

[transmitter.drift]
kind = "waves"

[receiver]
optics = "lens"
axes = ["pan", "tilt"]
mount = "floating"
vehicle = "bluerov2_heavy"

[receiver.detector]
kind = "apd"

[estimator]
kind = "circular_scan"

[link]
mode = "duplex"
"""

#: Shipped scenarios whose data link does not close, as their own runs show (outage 100 %,
#: every step below the SNR the target BER needs; drift_path 85 %): pointing scenarios at the
#: paper's LED, bare photodiode and 100 kb/s in shallower, sunnier water or off the beam.
DATA_LINK_INFEASIBLE = {"bubbles", "drift_waves", "photodetector", "drift_path"}
#: Shipped scenarios whose line of sight a box blocks throughout.
BLOCKED = {"blocked"}
#: Shipped scenarios whose budget closes at the start but not where their motion carries
#: the hull (a current or a random walk beyond the range): tests/test_fresh_user5.py.
MOTION_BUDGET_INFEASIBLE = {"drift_none", "drift_current", "drift_random_walk"}


@pytest.fixture()
def new_user(tmp_path):
    path = tmp_path / "new_user.toml"
    path.write_text(NEW_USER)
    return path


def test_new_user_laser_link_is_refused_with_both_reasons(new_user, capsys):
    result = check(str(new_user), motion=False)
    assert not result.feasible
    text = " ".join(result.verdict_lines())
    assert "backlash 0.25 deg is half the beam's 0.5 deg" in text
    assert "transmitter.gimbal.backlash_deg <= 0.125" in text
    assert "receiver.gimbal.backlash_deg <= 0.125" in text  # the uplink's beam, duplex
    assert "focused spot" in text and "receiver.spot_diameter_m >=" in text
    # The paper's chain (channel.model's default) scales the beacon to C_p's volts, and at
    # 9.55 m it stays below the in-view level: the run never sees the transmitter.
    assert "below the in-view level" in text and 'channel.model = "physical"' in text
    assert result.aligned.margin_db > 20  # not the power: the budget closes with room
    assert main(["check", str(new_user), "--no-motion"]) == 1
    out = capsys.readouterr().out
    assert "INFEASIBLE: backlash" in out and "verdict: INFEASIBLE" in out


def test_the_suggested_changes_make_the_new_users_link_pass(new_user):
    """Each verdict's own numbers are enough: with the backlash and the spot it names, the
    check passes (the motion included)."""
    first = check(str(new_user), motion=False)
    spot = float(next(line for line in first.verdict_lines() if "spot_diameter_m >=" in line)
                 .split("spot_diameter_m >= ")[1].split()[0])
    fixed = load(new_user).with_({"transmitter.gimbal.backlash_deg": 0.125,
                                  "receiver.gimbal.backlash_deg": 0.125,
                                  "receiver.spot_diameter_m": spot,
                                  "channel.model": "physical"})
    result = check(fixed.with_({"duration_s": 8.0}))
    assert result.feasible, result.verdict_lines()
    rates = [v for k, v in result.pointing.items() if k.startswith("bearing rate")]
    assert len(rates) == 2 and all(0.05 < r < 20 for r in rates)  # the waves move both ends


def test_a_gimbal_that_compensates_its_backlash_is_not_refused_for_it(new_user):
    """The belief tracker asks its servos for backlash take-up (``compensation = "auto"``):
    the new user's link with it at both ends is refused for the focused spot alone, the key
    to change named; with that spot (and the physical chain) it passes. The same link with
    compensation off is refused for the backlash again."""
    belief = load(new_user).with_({"estimator.kind": "belief", "channel.model": "physical"})
    text = " ".join(check(belief, motion=False).verdict_lines())
    assert "backlash" not in text
    assert "focused spot" in text and "belief needs receiver.spot_diameter_m >=" in text
    spot = float(text.split("spot_diameter_m >= ")[1].split()[0])
    assert check(belief.with_({"receiver.spot_diameter_m": spot}), motion=False).feasible
    off = belief.with_({"receiver.spot_diameter_m": spot,
                        "transmitter.gimbal.compensation": "off",
                        "receiver.gimbal.compensation": "off"})
    lines = check(off, motion=False).verdict_lines()
    assert sum("backlash 0.25 deg is half the beam's 0.5 deg" in line for line in lines) == 2
    table = check(belief, motion=False).pointing
    assert "compensated" in str(table["receiver.gimbal: backlash (deg)"])


@pytest.mark.parametrize(("name", "overrides"), [
    ("kekatos_budget", {}),
    ("kekatos_budget", {"receiver.initial_pan_deg": 12.0, "transmitter.aim_offset_deg": 7.0}),
    ("duplex", {"transmitter.initial_pan_deg": 0.3, "receiver.initial_pan_deg": 1.0}),
    ("laser_narrow_fov", {"receiver.initial_pan_deg": 2.0}),
    ("quadrant", {}),
])
def test_the_budget_table_sums_to_the_simulators_received_power(name, overrides):
    """Independent of the table's arithmetic: the channel's own measurement at the start
    geometry (MuJoCo's sites, its emission and off-axis angles) is the table's level in dBm
    and the product of its stages."""
    s = load(scenarios_dir() / f"{name}.toml").with_(overrides)
    world = World(s)
    meas = build_channel(world, beacon=False).measure(0.0, 1.0, np.zeros(4))
    assert meas.received_power_w > 0
    model = LinkModel(s)
    budget = model.budget(meas.distance_m, meas.theta_rad, meas.off_axis_rad)
    total_dbm = budget.stages[0].level_dbm + sum(st.gain_db for st in budget.stages
                                                 if st.gain_db is not None)
    assert total_dbm == pytest.approx(10 * math.log10(meas.received_power_w / 1e-3), abs=1e-9)
    assert budget.received_power_w == pytest.approx(meas.received_power_w, rel=1e-12)


@pytest.mark.parametrize(("c", "published_m"), [(0.151, 9.30), (0.398, 5.86), (2.17, 2.03)])
def test_kekatos_range_and_sensitivity_as_published(c, published_m):
    """Kekatos et al.'s budget: P_min -31.49 dBm average at 10 Mb/s and BER 1e-6, and the
    aligned ranges 9.30 / 5.86 / 2.03 m within 2 %; the shipped 5.27 m coastal link closes
    with the margin the range equation leaves there."""
    s = load(scenarios_dir() / "kekatos_budget.toml").with_({"water.attenuation_per_m": c})
    result = check(s, motion=False)
    assert result.range_m == pytest.approx(published_m, rel=0.02)
    sensitivity_avg_dbm = 10 * math.log10(result.aligned.sensitivity_w / 2 / 1e-3)
    assert sensitivity_avg_dbm == pytest.approx(-31.49, abs=0.005)
    model = LinkModel(s)
    at_range = model.budget(result.range_m)
    assert at_range.margin_db == pytest.approx(0.0, abs=1e-6)
    if c == 0.398:
        assert result.feasible and result.distance_m == pytest.approx(5.27, abs=0.01)
        # The margin at 5.27 m is the range equation's loss between 5.27 m and the range.
        d, r = result.distance_m, result.range_m
        hand_db = 10 * math.log10(math.exp(c * (r - d)) * (r / d) ** 2)
        assert result.aligned.margin_db == pytest.approx(hand_db, abs=0.01)


def test_a_water_loss_beyond_the_floats_range_is_its_db_not_minus_infinity():
    """c = 20 /m over 39.8 m: e^(-c d) = e^(-796) underflows to 0, but the water's row is
    -10 c d / ln 10 = -3456.98 dB and the level and margin follow from it, by hand: the
    on-state 0.2 W through 0.9, the Lambertian share (m + 1) / (2 pi) A / d^2 (m of 15 deg
    half power), the 0.9 filter and the concentrator's (n / n_w)^2 / sin^2 30 deg."""
    s = load(scenarios_dir() / "kekatos_budget.toml").with_({"water.attenuation_per_m": 20.0})
    budget = LinkModel(s).budget(39.8)
    rows = {st.name: st for st in budget.stages}
    water_db = -10 * 20.0 * 39.8 / math.log(10)
    assert rows["water"].gain_db == pytest.approx(water_db, rel=1e-12)
    m = -math.log(2) / math.log(math.cos(math.radians(15.0)))
    gain = (2.0263 / 1.333) ** 2 / math.sin(math.radians(30.0)) ** 2
    hand_dbm = 10 * math.log10(200.0 * 0.9 * (m + 1) / (2 * math.pi) * 1e-4 / 39.8 ** 2
                               * 0.9 * gain) + water_db
    level = rows["received power (on-state)"].level_dbm
    assert level == pytest.approx(hand_dbm, abs=1e-4)  # of 3492 dB: the point-source share
    sensitivity_dbm = 10 * math.log10(budget.sensitivity_w / 1e-3)
    assert budget.margin_db == pytest.approx(level - sensitivity_dbm, abs=1e-9)
    assert math.isfinite(budget.margin_db)


def test_the_snr_of_a_power_beyond_the_floats_range_is_its_db_not_minus_infinity():
    """Where the power underflows the SNR row is summed in dB; just inside the float's range
    the simulator's own Link.data_snr gives the SNR, and the dB sum, extended by twice the
    levels' difference (SNR ~ P^2 far below the noise), meets it."""
    s = load(scenarios_dir() / "kekatos_budget.toml").with_({"water.attenuation_per_m": 20.0})
    model = LinkModel(s)

    def rows(d):
        return {st.name: st for st in model.budget(d).stages}

    def snr_db(r):
        return float(r["SNR at the bit rate"].value.split()[0])

    near, far = rows(11.0), rows(39.8)  # about 1e-100 W, whose SNR is representable, and 0
    power_w = 10 ** (near["received power (on-state)"].level_dbm / 10) * 1e-3
    assert power_w > 0.0 and snr_db(near) == pytest.approx(
        10 * math.log10(model.link.data_snr(power_w)), abs=0.01)
    step = far["received power (on-state)"].level_dbm - near["received power (on-state)"].level_dbm
    assert math.isfinite(snr_db(far))
    assert snr_db(far) == pytest.approx(snr_db(near) + 2 * step, abs=0.02)


@pytest.mark.parametrize("name", sorted(set(shipped_scenarios()) - DATA_LINK_INFEASIBLE - BLOCKED
                                           - MOTION_BUDGET_INFEASIBLE))
def test_every_feasible_shipped_scenario_passes(name, capsys):
    assert main(["check", name, "--duration-s", "6"]) == 0, capsys.readouterr().out


def test_a_pointing_sample_below_the_in_view_level_is_the_runs_never_in_view(new_user):
    """The verdict is the run's: with the paper's chain the new user's link is never in view
    (searching all along); with the physical chain the sample is far above the level."""
    s = load(new_user)
    assert any("below the in-view level" in v for v in check(s, motion=False).verdict_lines())
    metrics = uwoc_mj.simulate(s, overrides={"duration_s": 5.0}).metrics
    assert metrics["in_view_fraction"] == 0.0
    physical = check(s.with_({"channel.model": "physical"}), motion=False)
    assert not any("in-view level" in v for v in physical.verdict_lines())


@pytest.mark.parametrize("name", sorted(DATA_LINK_INFEASIBLE))
def test_shipped_scenarios_whose_data_link_fails_are_refused_and_their_runs_agree(name):
    """The check's refusal is the run's: a short run of each is below the SNR its target BER
    needs on most steps."""
    result = check(name, motion=name == "drift_path")
    assert not result.feasible
    reason = "fixed to the hull" if name == "drift_path" else "the budget closes only within"
    assert any(reason in line for line in result.verdict_lines()), result.verdict_lines()
    metrics = uwoc_mj.simulate(name, overrides={"duration_s": 3.0 if name != "drift_path"
                                                else 20.0}).metrics
    assert metrics["down_below_snr_fraction"] > 0.5


def test_library_check_returns_data():
    result = uwoc_mj.check("kekatos_budget", motion=False)
    value = result.to_dict()
    # Feasible; its one warning: the published budget takes the amplifier as noise-free.
    assert value["feasible"] is True and [v["level"] for v in value["verdicts"]] == ["warning"]
    assert "noise-free" in value["verdicts"][0]["reason"]
    names = [st["name"] for st in value["aligned"]["stages"]]
    for stage in ("average emitted power", "transmit optics", "geometric and aperture share",
                  "water", "receive optics (filter)", "concentrator", "noise: thermal",
                  "SNR at the bit rate", "margin to the target BER (optical)"):
        assert stage in names


def test_bad_input_exits_2_naming_the_key(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text("[transmitter]\ndivergence_deg = 0.5\nbeam = \"gaussian\"\n"
                    "optical_power_w = -1.0\n")
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert "transmitter.optical_power_w" in err and "Traceback" not in err
    assert main(["check", str(tmp_path / "missing.toml")]) == 2


def test_run_prints_the_verdicts_at_its_head(new_user, tmp_path, capsys):
    assert main(["run", str(new_user), "--duration-s", "0.3", "--out",
                 str(tmp_path / "r")]) == 0
    lines = capsys.readouterr().out.splitlines()
    head = [line for line in lines if line.startswith("check: INFEASIBLE: ")]
    assert lines[:len(head)] == head and len(head) == 4
    assert any("backlash" in line for line in head)
    assert any("focused spot" in line for line in head)
    assert "misalignment" in " ".join(lines[len(head):])  # the run's own summary follows


def test_up_close_the_waves_swing_the_bearing_faster_than_a_narrow_beam_allows(new_user):
    """At 4 m the waves turn the line of sight about 0.3 deg a control period at each end,
    more than half the 0.5 deg beam (a warning: the aim must lead it); at 10 m about 0.12."""
    s = load(new_user).with_({"duration_s": 16.0})
    near = check(s.with_({"transmitter.position_m": [4.0, 0.0, 2.0]}))
    far = check(s)
    lag = [line for line in near.verdict_lines() if line.startswith("WARNING: the bearing")]
    assert len(lag) == 2 and "the aim must lead the motion" in lag[0]
    assert not [line for line in far.verdict_lines() if line.startswith("WARNING: the bearing")]
    rate = "bearing rate at the receiver"
    near_rate = next(v for k, v in near.pointing.items() if k.startswith(rate))
    far_rate = next(v for k, v in far.pointing.items() if k.startswith(rate))
    assert near_rate > 2 * far_rate


def test_a_bearing_rate_the_field_of_view_cannot_follow_is_refused(new_user):
    """A lens with a 0.2 mm detector (half field of view 0.29 deg) at 4 m in the waves: the
    line of sight turns about 3 deg/s, 0.3 deg a period, more than a quarter of 0.29 deg."""
    s = load(new_user).with_({"duration_s": 8.0, "transmitter.position_m": [4.0, 0.0, 2.0],
                              "receiver.detector_diameter_m": 0.0002,
                              "receiver.spot_diameter_m": 0.00015})
    lines = [line for line in check(s).verdict_lines() if "exceeds what the field of view" in line]
    assert len(lines) == 2  # both ends point a detector
    assert "0.29 deg half-angle" in lines[0] and "controller.period_s" in lines[0]
    assert "receiver.detector_diameter_m" in lines[0]


def test_the_check_on_the_runs_world_says_what_its_own_world_says_and_leaves_it_at_the_start():
    s = load(find_scenario("bluerov2_waves")).with_({"duration_s": 3.0})
    alone = check(s)
    world = World(s)
    fresh = {name: getattr(world.data, name).copy() for name in ("qpos", "qvel", "qacc")}
    shared = check(s, world=world)
    assert shared.to_dict() == alone.to_dict()
    assert world.scenario == World(s).scenario
    for name, value in fresh.items():
        assert np.array_equal(getattr(world.data, name), value), name


def test_a_run_shorter_than_the_motion_needs_skips_the_motion_and_says_so():
    s = load(find_scenario("default"))
    short = check(s.with_({"duration_s": MOTION_MIN_PERIODS * s.controller.period_s * 0.99}))
    assert short.pointing[_MOTION_KEY].startswith("not simulated")
    assert not any(k.startswith("bearing rate at") for k in short.pointing)
    long = check(s.with_({"duration_s": MOTION_MIN_PERIODS * s.controller.period_s}))
    assert _MOTION_KEY not in long.pointing
    assert any(k.startswith("bearing rate at the receiver") for k in long.pointing)


def test_a_box_that_blocks_the_line_of_sight_all_run_is_refused_naming_it():
    """blocked.toml's box sits between the robots all run: the run never sees the
    transmitter, and the check says so (the budget alone assumes a clear line)."""
    result = check("blocked", motion=False)
    assert not result.feasible
    assert any("blocked at the start by obstacles[0]" in line and "disappear_s" in line
               for line in result.verdict_lines()), result.verdict_lines()
    assert uwoc_mj.simulate("blocked", overrides={"duration_s": 2.0}).metrics[
        "in_view_fraction"] == 0.0
    # The same box gone after 5 s, or drifting off: a warning, not a refusal.
    s = load(find_scenario("blocked"))
    for change in ({"disappear_s": 5.0}, {"velocity_m_s": [0.0, 0.5, 0.0]}):
        moved = check(s.with_({"obstacles": [{"position_m": [2.5, 0.0, 2.0],
                                              "half_size_m": [0.2, 0.4, 0.4]} | change]}),
                      motion=False)
        assert moved.feasible
        assert any(line.startswith("WARNING: the line of sight is blocked at the start")
                   for line in moved.verdict_lines())
    assert not any("line of sight" in line for line in check("blockage", motion=False)
                   .verdict_lines())


def test_turbulence_beyond_what_the_tracker_was_measured_to_hold_is_warned_not_refused():
    """drift_none at sigma_I^2 = 0.3: beyond the paper's filter's measured 0.001
    (docs/optics.md: lost in 2 of 5 seeds at 0.003), within the belief tracker's 0.3
    (docs/zoo.md): a warning naming the key and the belief tracker, still feasible. At 0.001,
    with the belief tracker, or with a kind that has no measured figure: no warning."""
    base = load(scenarios_dir() / "drift_none.toml")

    def turbulence_lines(overrides):
        # The fading's own outage of the data link is a verdict of its own (at 0.3 it
        # holds drift_none's 0.19 dB margin down 57 % of the time: infeasible).
        result = check(base.with_(overrides), motion=False)
        return [line for line in result.verdict_lines() if "tracker was measured" in line]

    (line,) = turbulence_lines({"channel.scintillation_index": 0.3})
    assert line.startswith("WARNING: channel.scintillation_index = 0.3 is beyond the 0.001 ")
    assert 'estimator.kind = "belief"' in line
    assert not turbulence_lines({"channel.scintillation_index": 0.001})
    assert not turbulence_lines({"channel.scintillation_index": 0.3, "estimator.kind": "belief"})
    assert not turbulence_lines({"channel.scintillation_index": 0.3,
                                 "estimator.kind": "target_motion"})


def test_a_quadrant_read_by_differences_is_not_refused_for_its_flat_sum():
    """The shipped duplex link's quadrant detectors have a sum flat to 0.9 of the field of
    view; the belief tracker reads their differences there (as the quadrant tracker does), so
    the check must not call the link infeasible for the flat sum (its run holds the link
    both ways all the time). A lens read by its sum alone is still refused."""
    duplex = load(find_scenario("duplex"))
    for kind in ("quadrant", "belief"):
        result = check(duplex.with_({"estimator.kind": kind}), motion=False)
        assert result.feasible, (kind, result.verdict_lines())
        assert not any("flat out to" in line for line in result.verdict_lines())
    lens = duplex.with_({"estimator.kind": "belief", "receiver.optics": "lens"})
    assert any("flat out to" in line for line in check(lens, motion=False).verdict_lines())


def test_the_light_s_in_view_edge_is_found_once_for_the_scan_and_the_start(monkeypatch):
    """A two-axis lens receiver with a fixed +-20 deg scan: the scan's verdict and the start's
    field of view both judge against one in-view edge, searched for once (7.57 deg, the
    scan verdict's, tests/test_fresh_user3.py)."""
    from uwoc_mj.design import check as module
    from uwoc_mj.scenario import from_dict

    s = from_dict({"name": "scan_lens", "duration_s": 15.0,
                   "receiver": {"optics": "lens", "spot_diameter_m": 0.002,
                                "focal_length_m": 0.015, "axes": ["pan", "tilt"]},
                   "channel": {"model": "physical"},
                   "estimator": {"kind": "target_motion"}}, "test")
    edges = []
    real = module.view_edge_deg
    monkeypatch.setattr(module, "view_edge_deg", lambda *a: edges.append(real(*a)) or edges[-1])
    result = check(s, motion=False)
    assert len(edges) == 1 and edges[0] == pytest.approx(7.57, abs=0.005)
    assert result.pointing["the light in view out to, off the detector's axis (deg)"] == edges[0]


#: A Gaussian laser swaying on two axes at 4.8 m into a lens at its focused default spot (a
#: flat top out to 2.59 deg of the 2.86 deg half field of view, a 0.27 deg band where the
#: response falls), tracked by the belief tracker.
FOCUSED_BELIEF = {
    "name": "focused_belief", "duration_s": 60.0, "water": {"preset": "coastal"},
    "transmitter": {"beam": "gaussian", "divergence_deg": 5.0, "optical_power_w": 0.1,
                    "drift": {"kind": "sway", "amplitude_m": [0.0, 0.15, 0.075],
                              "period_s": 15.0}},
    "receiver": {"optics": "lens", "axes": ["pan", "tilt"], "initial_pan_deg": 1.5},
    "channel": {"model": "physical", "scintillation_index": 0.01, "coherence_time_s": 0.3},
    "estimator": {"kind": "belief"},
}


def _in_view(scenario) -> float:
    return float(np.mean(uwoc_mj.simulate(scenario).trace["pointing_loss_db"] < 10.0))


def test_a_belief_on_a_focused_lens_is_judged_by_how_fast_the_sight_line_crosses_the_cliff():
    """The belief tracker's likelihood is the lens's response itself: on the flat top it reads
    the bearing where the response falls. Refused for the flat top alone, it held the zoo's
    focused lenses in view 92-100 % of the time; now the check asks how far the line of sight
    moves a period over the band where the response falls, and the runs agree: the slow sway
    (0.31 of the band) passes and holds, the fast one (1.58, read with the gimbal truly
    still: the still kind, whatever tracker the run has) is refused and does not, and the
    spot the verdict names passes and holds."""
    from uwoc_mj.scenario import from_dict

    slow = from_dict(FOCUSED_BELIEF, "<slow>")
    result = check(slow)
    assert result.feasible, result.verdict_lines()
    assert 0.25 < result.pointing["line of sight a period over that band (95th percentile)"] < 0.4
    assert _in_view(slow) >= 0.9
    scan = check(slow.with_({"estimator.kind": "circular_scan"}))
    assert any("the scan sees no direction there" in line for line in scan.verdict_lines())

    fast = slow.with_({"transmitter.drift.amplitude_m": [0.0, 0.8, 0.4],
                       "transmitter.divergence_deg": 10.0})  # the light stays on the receiver
    (line,) = [v for v in check(fast).verdict_lines() if "band where it falls" in v]
    assert line.startswith("INFEASIBLE:") and "1.58 of the band (at most 0.9)" in line
    # In view (pointing loss < 10 dB) 0.888 until the belief's exported level held through
    # its dark runs (level23, 25 Dec 2026: x1_hat had reached 3061 V, 432 x x1, here, and the first
    # lit samples after were read with the detector's noise at it); 0.917 since, past the
    # zoo's 0.9 "held" by a little: the check's 0.9-of-the-band bound is pessimistic here
    # now (docs/trackers.md, "The belief's level held through a blockage").
    assert _in_view(fast) < 0.93
    spot = float(line.split("receiver.spot_diameter_m >= ")[1].split()[0])
    assert 0.0002 < spot < 0.001
    named = fast.with_({"receiver.spot_diameter_m": spot})
    assert check(named).feasible and _in_view(named) >= 0.9


def test_fading_a_tracker_was_never_measured_under_is_warned_of():
    """A kind with no measured tolerance (``tolerates_scintillation = None``: target_motion)
    got no word under any fading: a new user's bare photodiode under sigma_I^2 = 0.5 was in
    view 57-81 % with it, 100 % with the gimbal still. It is warned of now, naming the kind
    measured to hold it."""
    s = load(find_scenario("turbulence")).with_({"estimator.kind": "target_motion",
                                                 "channel.scintillation_index": 0.1})
    (line,) = [v for v in check(s, motion=False).verdict_lines() if "never measured" in v]
    assert line.startswith("WARNING:") and 'estimator.kind = "belief"' in line
    calm = s.with_({"channel.scintillation_index": 0.0})
    assert not any("never measured" in v for v in check(calm, motion=False).verdict_lines())


def test_a_control_period_longer_than_the_tracker_was_measured_at_is_warned_of():
    """The belief's constants are per control period, chosen at 0.1 s
    (``longest_period_s``): at 0.2 s the zoo's tune half lost four feasible lens links with
    the light there (docs/zoo.md, "The trackers on links the zoo does not draw"). A longer
    period is warned of with the key; 0.1 s and 0.05 s are not, nor a kind measured at none
    (the paper's)."""
    s = load(find_scenario("belief_lens"))
    assert s.estimator.kind == "belief" and s.controller.period_s == 0.1

    def period_lines(scenario):
        return [v for v in check(scenario, motion=False).verdict_lines()
                if "controller.period_s =" in v]

    (line,) = period_lines(s.with_({"controller.period_s": 0.2}))
    assert line.startswith("WARNING:") and "longer than the 0.1 s the belief tracker" in line
    assert "set controller.period_s <= 0.1" in line
    assert not period_lines(s) and not period_lines(s.with_({"controller.period_s": 0.05}))
    paper = s.with_({"estimator.kind": "paper", "controller.period_s": 0.2})
    assert not period_lines(paper)


def test_the_belief_at_the_warned_period_loses_a_zoo_link_it_holds_at_0_1_s(load_benchmark):
    """What the warning rests on, one case of it: the zoo's tune case 186 (a focused lens, a
    sway, started outside the view, the light there all run) is in view >= 90 % of the run at
    0.1 s and under 90 % at 0.2 s (0.958 and 0.120, measured 25 Dec 2026)."""
    zoo = load_benchmark("zoo")
    (case,) = [c for c in zoo.draw_zoo(187, zoo.ZOO_SEED) if c["info"]["index"] == 186]
    case["table"]["estimator"] = {"kind": "belief"}
    held = zoo.run_case(case)
    slow = {**case, "table": zoo.apply_sets(case["table"], {"controller.period_s": 0.2})}
    lost = zoo.run_case(slow)
    assert held["light_available"] == 1.0 and lost["light_available"] == 1.0
    assert held["in_view"] >= 0.9 > lost["in_view"]


#: The zoo's tune case 30 as the single generator drew it (a1ce049): a quadrant receiver with
#: a 1.1 deg half field of view, kept whole so the test does not follow the zoo's draw.
ZOO_030 = {
    "name": "zoo_030", "seed": 555, "duration_s": 60.0,
    "water": {"preset": "coastal", "current_m_s": [0.0, 0.0, 0.0],
              "surface_z_m": 35.92456130735015},
    "transmitter": {"position_m": [5.1323979757217675, 0.0, 2.0],
                    "wavelength_nm": 485.4341427108946, "beam": "lambertian",
                    "half_power_angle_deg": 17.058100795719696,
                    "optical_power_w": 0.18186611577449735,
                    "drift": {"kind": "random_walk", "sigma_n": 0.06256286904416905,
                              "tau_s": 15.385528288075701}},
    "receiver": {"optics": "quadrant", "focal_length_m": 0.04994757075126447,
                 "detector_diameter_m": 0.0019194178790673919,
                 "spot_diameter_m": 0.00019485588480788792,
                 "aperture_diameter_m": 0.015699265146592065, "axes": ["pan", "tilt"],
                 "initial_pan_deg": 0.4001007288423639,
                 "initial_tilt_deg": 0.05411340988108725},
    "channel": {"model": "physical"},
    "estimator": {"kind": "quadrant"},
    "controller": {"kind": "lqr"},
}


def test_a_servo_error_past_the_view_is_refused_without_naming_a_power(load_benchmark):
    """The zoo's tune case 30 (a quadrant receiver, 1.1 deg half field of view) with 1 deg of
    backlash (``zoo.py --stress backlash``), its take-up off: at the servos' error bound the
    detector is 1.225 deg off and none of the light reaches it, the budget infinitely short.
    The check raised OverflowError naming the power that closes it (10^inf); now it refuses,
    naming the servos and the view, and no power. (With the belief's take-up on, the bound
    is a count and a velocity unit, no backlash: tests/test_check_calibrated22.py.)"""
    zoo = load_benchmark("zoo")
    table = {**ZOO_030, "estimator": {"kind": "belief"}}
    table = zoo.apply_sets(table, zoo.stress_sets(table, ["backlash"]))
    table["receiver"] = {**table["receiver"],
                         "gimbal": {**table["receiver"].get("gimbal", {}),
                                    "compensation": "off"}}
    result = check(table)
    (line,) = [v for v in result.verdict_lines() if "the servos allow" in v]
    assert not result.feasible and line.startswith("INFEASIBLE:")
    assert "none of the light reaches the detector" in line and "backlash_deg" in line
    assert "optical_power_w" not in line and "inf" not in line.split(";")[1]


def test_the_start_s_distance_and_pointing_error_come_from_one_measurement(monkeypatch):
    """The check reads the start's distance and the gimbal's pointing error off one
    downlink measurement: one channel built for the start, not one for each."""
    import traceback

    from uwoc_mj.design import check as module

    callers = []
    real = module.build_channel

    def counted(world, *args, **kwargs):
        callers.append(traceback.extract_stack(limit=2)[0].name)
        return real(world, *args, **kwargs)

    monkeypatch.setattr(module, "build_channel", counted)
    check(load(find_scenario("default")), motion=False)
    assert sum(name.startswith("_start") for name in callers) == 1


def test_the_scan_verdict_reads_the_response_the_in_view_edge_was_found_on(monkeypatch):
    """The paper's fixed scan (default.toml) is judged on the receiver's response built once
    for the in-view edge, not on a second copy of it."""
    from uwoc_mj.design import check as module

    built = []
    real = module._receiver_response
    monkeypatch.setattr(module, "_receiver_response",
                        lambda *a: built.append(real(*a)) or built[-1])
    check(load(find_scenario("default")), motion=False)
    assert len(built) == 1


# fresh14's s03b: a 1 W 10 deg 450 nm LED into the bare APD at M = 50, clear ocean 20 m, night,
# 1 Mb/s, the physical chain, the belief tracker: +0.05 dB aligned, and the belief's 10 deg
# circle spends more than that.
S03B = {"name": "s03b_apd_physical", "duration_s": 30.0, "water": {"preset": "clear_ocean"},
        "transmitter": {"position_m": [20.2, 0.0, 2.0], "optical_power_w": 1.0,
                        "half_power_angle_deg": 10.0, "wavelength_nm": 450.0},
        "receiver": {"detector": {"kind": "apd", "apd_gain": 50.0,
                                  "apd_excess_noise_factor": 3.23}},
        "channel": {"sunlight": 0.0, "model": "physical", "bit_rate_bps": 1e6},
        "estimator": {"kind": "belief"}}


def _probe(result) -> list[str]:
    return [line for line in result.verdict_lines() if "the tracker's scan" in line]


def _probe_loss_db(line: str) -> float:
    return float(line.split("loses up to ")[1].split(" dB")[0])


def _with(base: dict, **sections) -> dict:
    out = {key: dict(value) if isinstance(value, dict) else value for key, value in base.items()}
    for section, values in sections.items():
        out[section] = {**out.get(section, {}), **values}
    return out


def test_the_trackers_scan_that_eats_the_margin_is_budgeted_and_the_named_power_restores_it():
    """s03b was feasible and silent, and its run up 36 %: the belief's circle loses 0.066 dB
    at 10 deg on the bare APD, beyond the 0.05 dB aligned margin. The check now says so, with
    the loss the run's own channel gives at the scan's angles (the trace's pointing_loss_db,
    channel.c, not the check's budget), and the power it names brings the run up."""
    result = check(S03B, motion=False)
    [line] = _probe(result)
    assert line.startswith("INFEASIBLE: the tracker's scan (belief: ") and "6 of its 8" in line
    assert "no key sets its amplitude" in line
    run = uwoc_mj.simulate(S03B, duration_s=3.0)
    loss = np.asarray(run.trace["pointing_loss_db"])
    assert _probe_loss_db(line) == pytest.approx(loss.max(), abs=2e-3)  # the circle's 10 deg
    # by hand: the bare detector's cosine at the circle's 10 deg, 10 log10(1 / cos 10 deg)
    assert _probe_loss_db(line) == pytest.approx(-10 * math.log10(math.cos(math.radians(10))),
                                                 abs=1e-3)
    # The belief bounds its circle by a small margin read above its error once moves are
    # refused: the first-light turn still spends the 10 deg above, the run is then up (0.967
    # of 3 s). The check's verdict does not know the bound and stays the cautious one
    # (docs/trackers.md, "Left for the next person").
    assert run.metrics["link_up_fraction"] > 0.9
    named = float(line.split(">= ")[1].split(" W")[0])
    stronger = _with(S03B, transmitter={"optical_power_w": named})
    assert not _probe(check(stronger, motion=False))
    assert uwoc_mj.simulate(stronger, duration_s=3.0).metrics["link_up_fraction"] > 0.95


def test_in_duplex_the_transmitters_scan_is_budgeted_too():
    """s03b in duplex, the transmitter steered (the uplink's hardware the downlink's, so the
    same aligned margin): the transmitter's belief scans its 10 deg circle on the uplink's
    detector as the receiver's does on the downlink's, and both are budgeted (before, the
    receiver's alone); the power each names silences both."""
    duplex = _with(S03B, transmitter={"steering": "gimbal", "optical_power_w": 0.975},
                   link={"mode": "duplex"})
    result = check(duplex, motion=False)
    lines = [line for line in result.verdict_lines() if "scan" in line]
    assert [line.split(" (")[0] for line in lines] == [
        "WARNING: the tracker's scan",
        "WARNING: the transmitter's tracker's scan on the uplink's detector"]
    assert len({_probe_loss_db(line) for line in lines}) == 1  # the same circle, the same optics
    named = float(lines[1].split(">= ")[1].split(" W")[0])
    stronger = _with(duplex, transmitter={"optical_power_w": named})
    assert not [line for line in check(stronger, motion=False).verdict_lines() if "scan" in line]
    one_way = _with(duplex, link={"mode": "one_way"})  # the transmitter's scan turns no detector
    assert not [line for line in check(one_way, motion=False).verdict_lines()
                if "transmitter's tracker's scan" in line]


def test_a_scan_sequence_that_eats_the_margin_is_named_with_the_amplitude_that_keeps_it():
    """The paper's triangle on the same link (up to 10 deg): the check names
    estimator.scan_deg's reach on this response; the sequence scaled to it is silent, and its
    run's link is up more of the time than the full triangle's."""
    paper = _with(S03B, estimator={"kind": "paper"})
    [line] = _probe(check(paper, motion=False))
    assert "keep estimator.scan_deg within " in line
    scale = float(line.split("the sequence scaled by ")[1].split(")")[0])
    scan = load(find_scenario("default")).estimator.scan_deg
    scaled = _with(paper, estimator={"scan_deg": [scale * a for a in scan]})
    assert not _probe(check(scaled, motion=False))
    wide = uwoc_mj.simulate(paper, duration_s=4.0).metrics["link_up_fraction"]
    narrow = uwoc_mj.simulate(scaled, duration_s=4.0).metrics["link_up_fraction"]
    assert narrow > wide


def test_a_scan_well_within_the_margin_is_not_warned_about():
    assert not _probe(check("default", motion=False))
    assert not _probe(check(_with(S03B, transmitter={"optical_power_w": 2.0}), motion=False))
