"""The link's margin told to the trackers (``TrackerContext.link_margin_db``): the closed-form
sensitivity of ``optics/link.py`` against scipy's root of the SNR equation, the aligned margin
against the design check's budget (``design/check.py``: a bisection and a sum of stages), and
a run's receiver told the check's number at the start distance, whatever the world's data did
before."""

import math

import pytest
from scipy import optimize

from uwoc_mj.design.check import check
from uwoc_mj.runner import Run
from uwoc_mj.scenario import load
from uwoc_mj.sim.hardware import build_link
from uwoc_mj.tracking.registry import TrackerContext

DEFAULT = "scenarios/default.toml"


def test_the_sensitivity_is_the_root_of_the_snr_equation():
    link = build_link(load(DEFAULT))
    root = optimize.brentq(lambda p: math.log(link.data_snr(p) / link.required_snr),
                           1e-15, 1e-3, xtol=1e-30, rtol=1e-14)
    assert link.sensitivity_w() == pytest.approx(root, rel=1e-12)
    assert link.data_snr(link.sensitivity_w()) == pytest.approx(link.required_snr, rel=1e-12)


def test_a_run_tells_its_tracker_the_design_checks_aligned_margin():
    s = load(DEFAULT)
    budget = check(s, motion=False)
    run = Run(s)
    context = run.loop.receiver.pointing.context
    assert context.link_margin_db == pytest.approx(budget.aligned.margin_db, abs=1e-9)
    # 2.44 dB: the default LED link at 4.77 m between the LED and the photodiode.
    assert context.link_margin_db == pytest.approx(2.442, abs=1e-3)
    # The world's data moved on (a run's end state): the next run is told the same.
    s_short = load(DEFAULT).with_({"duration_s": 1.0})
    Run(s_short, world=run.world).simulate()
    again = Run(s, world=run.world).loop.receiver.pointing.context.link_margin_db
    assert again == context.link_margin_db


def test_the_margin_is_unknown_where_nobody_says():
    assert TrackerContext().link_margin_db is None



#: fresh12's s06 (a new user's link, written outside the repository), 1 s of it.
STEERED = """name = "steered"
duration_s = 1.0
[transmitter]
position_m = [10.0, 0.0, 2.0]
beam = "lambertian"
half_power_angle_deg = 10.0
optical_power_w = 1.0
steering = "gimbal"
[transmitter.drift]
kind = "random_walk"
[receiver]
axes = ["pan", "tilt"]
[channel]
model = "physical"
[estimator]
kind = "belief"
[link]
mode = "MODE"
"""


@pytest.mark.parametrize("mode", ["duplex", "one_way"])
def test_a_steered_transmitters_ends_are_told_the_data_links_margin_not_the_beacons(
        mode, tmp_path):
    """A steered transmitter (fresh12's s06 link: 1 W 10 deg LEDs, bare PIN, 10 m): the ends
    point on beacons (``link.pointing = "beacon"``), and each end's tracker is told the
    design check's aligned margin of the data link (+1.51 dB at the start distance), in
    duplex and one way (the transmitter's end has no data detector there: the downlink it
    aims), not the beacon's 0.5 W 20 deg light against the data receiver's sensitivity
    (-7.31 dB, the channel the ends point on), which the trackers were told before."""
    path = tmp_path / "steered.toml"
    path.write_text(STEERED.replace("MODE", mode))
    s = load(str(path))
    assert s.topology.uses_beacons and s.topology.tx_steered
    budget = check(s, motion=False)
    assert budget.aligned.margin_db == pytest.approx(1.51, abs=0.01)
    loop = Run(s).loop
    for end in (loop.receiver, loop.transmitter):
        told = end.pointing.context.link_margin_db
        assert told == pytest.approx(budget.aligned.margin_db, abs=1e-9)
        beacon = end.channel.link.aligned_margin_db(budget.distance_m, end.channel.attenuation)
        assert beacon == pytest.approx(-7.31, abs=0.01)
