"""The belief's scan circle on a bare photodiode (``tracking/belief.py``'s pull-in and
first-light turn, ``supervisor.py``'s fit): in view whenever a still gimbal is.

A bare photodiode's cosine has no edge within the 20 deg reach of the scan stage, so the
circle runs at its whole 20 deg radius; its far side crosses the 30 deg field stop wherever
the pointing error passes 10 deg. The pulled-in point against the geometry by hand and a
brute-force search over t; the first-light turn's radius; an embodied run that the full
circle would take out of view three times while a still gimbal keeps it in view, and that
stays in view and still centres the gimbal.
"""

import math

import numpy as np
import pytest
from helpers import scenario

import uwoc_mj
from uwoc_mj.runner import Run
from uwoc_mj.scenario import STILL_GIMBAL, from_dict
from uwoc_mj.tracking import belief
from uwoc_mj.tracking.belief import BeliefTracker
from uwoc_mj.tracking.readings import Reading
from uwoc_mj.tracking.supervisor import CONTROL, FIT, HELD, HELD_STILL, Supervisor
from uwoc_mj.tracking.trackers import make_tracker_controllers


def _bare(theta_deg: float) -> float:
    """A bare photodiode: cos theta inside its 30 deg field stop, dark beyond."""
    return math.cos(math.radians(theta_deg)) if theta_deg <= 30.0 else 0.0


def _lens(theta_deg: float) -> float:
    """A lens whose response falls off within the stage's reach (its edge near 2.5 deg)."""
    return 0.5 * (1.0 - math.tanh((theta_deg - 2.5) / 0.3))


def _believing(n_axes: int, error_deg, std_deg: float, measured: bool = True,
               hold_still: bool = False) -> BeliefTracker:
    """A bare-photodiode belief whose posterior puts the transmitter ``error_deg`` (per axis)
    off the gimbal's axis with std ``std_deg``, still (no rate); ``measured``: the fading
    taken as measured by a turn of samples, at its prior's value (the prior's weight in the
    running mean gone)."""
    t = BeliefTracker(n_axes=n_axes, half_fov_deg=30.0, response=_bare, scan_reach_deg=20.0,
                      hold_still=hold_still)
    t.start_from(1.0, error_deg, std_deg)
    if measured:
        t._d1_prior_weight = 0.0
    return t


def test_the_circle_rides_the_edge_only_where_the_response_has_one_within_reach():
    bare = BeliefTracker(n_axes=1, half_fov_deg=30.0, response=_bare, scan_reach_deg=20.0)
    lens = BeliefTracker(n_axes=1, half_fov_deg=3.0, response=_lens, scan_reach_deg=5.0)
    assert not bare.rides_edge and lens.rides_edge
    assert bare.a_min_deg == bare.a_max_deg == 20.0  # cos 20 deg = 0.94: no edge to ride
    assert bare.walk_L == belief.NO_EDGE_GAIN_WALK and lens.walk_L == belief.GAIN_WALK
    # A lens's circle is the circle, every tick (a quarter turn: 90 deg on).
    assert lens.scan_deg(2) == pytest.approx((0.0, 0.0), abs=1e-12)
    assert lens.scan_deg(0) == (lens.amplitude_deg, 0.0)


def _stop(half_deg: float):
    """A bare photodiode with its field stop at ``half_deg``: cos theta inside, dark beyond."""
    return lambda theta_deg: (math.cos(math.radians(theta_deg)) if theta_deg <= half_deg
                              else 0.0)


def test_a_field_stop_within_reach_is_a_cliff_no_circle_rides():
    """A bare photodiode of fov_deg 30 (its stop at 15 deg, inside the 20 deg reach; cos 15
    deg = 0.966) falls to EDGE_RESPONSE off the stop, not down a slope: it has no edge to
    ride and is the cosine without one (pulled in, the gain's walk floored, held as a still
    gimbal), as at the default 60 deg. Riding it, the circle sat at 13.5 deg, 0.9 of the half
    field of view, 1.5 deg inside the stop. A lens's response falls continuously however
    steep (a spot a hundredth of the half field of view wide): it still rides its edge."""
    assert belief.falls_off_stop(_stop(15.0), 20.0)
    assert not belief.falls_off_stop(_stop(30.0), 20.0)  # above EDGE_RESPONSE at the reach
    assert not belief.falls_off_stop(_lens, 5.0)
    steep = lambda t: 0.5 * (1.0 - math.tanh((t - 2.5) / 0.03))  # noqa: E731
    assert not belief.falls_off_stop(steep, 5.0)
    narrow = BeliefTracker(n_axes=2, half_fov_deg=15.0, response=_stop(15.0),
                           scan_reach_deg=20.0, hold_still=True)
    assert not narrow.rides_edge and narrow.can_hold_still and narrow.may_hold_still
    assert narrow.walk_L == belief.NO_EDGE_GAIN_WALK
    assert narrow.a_min_deg == narrow.a_max_deg == pytest.approx(13.5)
    sharp = BeliefTracker(n_axes=1, half_fov_deg=3.0, response=steep, scan_reach_deg=5.0)
    assert sharp.rides_edge and sharp.walk_L == belief.GAIN_WALK


#: The zoo's tune case 32 as the single generator drew it (a1ce049), kept whole so the test
#: does not follow the zoo's draw (each case its own stream since 25 Dec 2026).
ZOO_032 = {
    "name": "zoo_032", "seed": 583, "duration_s": 60.0,
    "water": {"preset": "coastal", "current_m_s": [0.0, 0.0, 0.0],
              "surface_z_m": 20.215550159524213},
    "transmitter": {"position_m": [4.196274123934922, 0.0, 2.0],
                    "wavelength_nm": 516.4843983747155, "beam": "lambertian",
                    "half_power_angle_deg": 25.995629205096424,
                    "optical_power_w": 0.3840397880318887,
                    "drift": {"kind": "sway",
                              "amplitude_m": [0.0, 0.5321946039052413, 0.15965838117157238],
                              "period_s": 25.160552080364724}},
    "receiver": {"optics": "bare", "axes": ["pan", "tilt"],
                 "initial_pan_deg": 3.2940323840776338,
                 "initial_tilt_deg": -0.6649785515825908},
    "channel": {"model": "physical"},
    "estimator": {"kind": "target_motion"},
    "controller": {"kind": "lqr"},
}


def test_a_narrow_bare_photodiode_stays_in_view_where_a_still_gimbal_does(load_benchmark):
    """The zoo's tune case 32 (a bare photodiode, a two-axis sway, started 4.1 deg off) with
    fov_deg 30 (``zoo.py --stress narrow``): a still gimbal is in view all run; the circle
    riding the stop put the belief in view 0.797 of it (the detector past the stop 120 of
    600 periods, the posterior 1.8 deg off; a1ce049), pulled in 1.0 (measured 25 Dec 2026)."""
    zoo = load_benchmark("zoo")
    case = {"table": {**ZOO_032, "estimator": {"kind": "belief"}}, "info": {"index": 32}}
    case = {**case, "table": zoo.apply_sets(case["table"],
                                            zoo.stress_sets(case["table"], ["narrow"]))}
    assert case["table"]["receiver"]["fov_deg"] == 30.0
    tracked, still = zoo.run_case(case), zoo.run_case(case, open_loop=True)
    assert still["in_view"] == 1.0
    assert tracked["in_view"] >= 0.99


def test_a_quadrant_detector_has_no_circle_to_ride_and_keeps_the_gains_walk():
    """Without a scan (a quadrant detector's differences read the bearing) there is no
    circle, so none rides an edge; the gain's walk keeps GAIN_WALK's floor, the first-light
    turn and the scan are at rest."""
    quadrant = BeliefTracker(n_axes=2, half_fov_deg=3.0, response=_lens, scan_reach_deg=5.0,
                             qpd_response=lambda e_rad: math.tanh(math.degrees(e_rad) / 0.8))
    assert not quadrant.scan and quadrant.amplitude_deg == 0.0
    assert not quadrant.rides_edge
    assert quadrant.walk_L == belief.GAIN_WALK
    assert quadrant.scan_deg(0) == quadrant.first_light_scan_deg(0, True) == (0.0, 0.0)


def test_the_far_side_is_pulled_in_to_the_stop_less_two_stds_and_the_near_side_kept():
    """One axis, the transmitter believed 12 deg off (phi = G - b = 12) just after a fit
    (std 6 deg, the fit's floor of a fifth of the half field of view), a turn's signal well
    above the fading (turn_snr 1.9, the fading's D_m a tenth of its prior: FAR_SIDE_SIGMAS
    stds, not inflated): the detector may look at most rho = 30 - 2 x 6 = 18 deg off it.
    The far point (psi = +20, 12 + 20 = 32) comes in to t = (18 - 12) / 20 = 0.3, psi = 6;
    the near one (psi = -20, |12 - 20| = 8) stays."""
    t = _believing(1, [12.0], 1.0)
    t._d1 /= 10.0
    e = t.G[0] - t.mean[0]
    s = math.sqrt(t.var[0])
    assert e == pytest.approx(12.0, abs=1e-6) and s == pytest.approx(6.0, rel=0.01)
    assert t.turn_snr() >= belief.FADING_INFLATION_TURN_SNR
    assert t.in_view_deg == pytest.approx(30.0, abs=0.02)  # the stop, to the table's step
    rho = t.in_view_deg - 2.0 * s
    far = t.scan_deg(0)[0]
    assert far == pytest.approx(6.0, abs=0.15)
    assert abs(e + far) == pytest.approx(rho, abs=1e-9)
    assert t.scan_deg(4)[0] == pytest.approx(-20.0, abs=1e-12)
    assert t.scan_deg(2) == pytest.approx((0.0, 0.0), abs=1e-12)


def test_under_fading_the_far_point_keeps_three_posterior_stds_inside_the_stop():
    """The same posterior std (6 deg) under a fading that leaves a turn's signal at 0.19 of
    it (the fading prior, measured): above PULL_IN_TURN_SNR but under
    FADING_INFLATION_TURN_SNR, where the posterior is overconfident (mean z^2 up to 2.26 on
    the zoo's turbulent bare photodiodes): the std counts 1.5 times, rho = 30 - 2 x 1.5 x 6
    = 12 deg. Believed 7 deg off: the far point (7 + 20 = 27, inside the stop, outside rho)
    comes in to t = (12 - 7) / 20 = 0.25, psi = 5; the near one (|7 - 20| = 13 > 12) to
    t = (12 + 7) / 20 = 0.95, psi = -19. With two stds (rho 18) the far point would stay at
    14 deg, where a transmitter 2.1 stds off the mean (the zoo's lost periods: 2.1-2.3)
    is out of view."""
    t = _believing(1, [7.0], 1.0)
    s = math.sqrt(t.var[0])
    assert s == pytest.approx(6.0, rel=0.01)
    assert belief.PULL_IN_TURN_SNR <= t.turn_snr() < belief.FADING_INFLATION_TURN_SNR
    assert t.far_side_sigmas(t.turn_snr()) == 3.0
    rho = t.in_view_deg - 3.0 * s
    assert rho == pytest.approx(12.0, abs=0.2)
    far, near = t.scan_deg(0)[0], t.scan_deg(4)[0]
    assert far == pytest.approx(5.0, abs=0.2)
    assert abs(7.0 + far) == pytest.approx(rho, abs=1e-6)
    assert near == pytest.approx(-19.0, abs=0.2)
    assert abs(7.0 + near) == pytest.approx(rho, abs=1e-6)


def test_the_margin_bounds_the_circle_and_floors_at_the_first_light_turn():
    """Told the link's margin (``TrackerContext.link_margin_db``): the angle whose cosine loss
    spends it (:attr:`margin_deg`), 0.3 dB at acos(10^-0.03) = 21.05 deg (by hand, to the
    table's step), the in-view radius where the 30 deg stop never spends it (1 dB: 0.62 dB
    there), at least the first-light turn's 10 deg, below which the samples say nothing of
    pointing; unknown (None) or none at all (the budget does not close aligned, the data
    link down wherever the circle points): inf. Believed 2 deg off, std 6, the fading
    measured and the turn well above it, moves made: the far point keeps the believed
    bearing within the angle that spends the margin less the far point's 2 stds (0.5 dB:
    acos(10^-0.05) - 12 = 14.97 deg), at least 10 deg (0.1 dB: 12.28 - 12), and the view's
    30 - 12 = 18 deg where the stop never spends it (1 dB) or none is told."""
    def told(margin_db):
        return BeliefTracker(n_axes=1, half_fov_deg=30.0, response=_bare,
                             scan_reach_deg=20.0, link_margin_db=margin_db)
    hand = math.degrees(math.acos(10.0 ** (-0.03)))
    assert hand == pytest.approx(21.05, abs=0.01)
    assert told(0.3).margin_deg == pytest.approx(hand, abs=0.02)
    assert (min(told(1.0).in_view_deg, told(1.0).margin_deg)
            == min(told(None).in_view_deg, told(None).margin_deg) == told(None).in_view_deg)
    assert told(-0.57).margin_deg == told(0.0).margin_deg == told(None).margin_deg == math.inf
    assert told(0.05).margin_deg == pytest.approx(10.0, abs=1e-12)
    half = math.degrees(math.acos(10.0 ** (-0.05)))
    assert half == pytest.approx(26.97, abs=0.01)
    for margin_db, rho in ((0.1, 10.0), (0.5, half), (1.0, None), (None, None)):
        t = told(margin_db)
        t.start_from(1.0, [2.0], 1.0)
        t._d1_prior_weight = 0.0
        t._d1 /= 10.0
        s = math.sqrt(t.var[0])
        assert s == pytest.approx(6.0, rel=0.01)
        e = t.G[0] - t.mean[0]
        want = (t.in_view_deg - 2.0 * s if rho is None else rho - 2.0 * s if rho == half
                else rho)
        t.move_decided(True)
        assert abs(e + t.scan_deg(0)[0]) == pytest.approx(want, abs=0.02)


def test_the_present_margin_follows_the_level_and_a_refused_move_pulls_the_circle_in():
    """The circle weighed against its cost (``BeliefTracker._spend_deg``): the margin now is
    the one told plus 10 log10 of the receiver's level on the axis (V over the response at
    the scan's offset, over two turns of lit samples) since the first such window: 0.7 dB
    told, samples on a 20 deg circle at cos psi, then at 10^-0.02 of that: 0.5 dB, by hand
    (the window sliding over both in between), and a dark sample starts the window again.
    Where the angle that spends it is inside the in-view radius (acos 10^-0.05 = 26.97 deg)
    the far point keeps the believed bearing within it less 2 stds (14.97 deg) while the
    supervisor makes the moves, and within the first-light turn's 10 deg while it refuses
    them (the samples then change nothing the gimbal does); a margin the stop never spends
    (0.7 dB, 0.62 dB at 30 deg) or none at all (-0.1 dB: the data link down wherever the
    circle points) leaves the view's bound, 30 - 2 x 6 = 18 deg, refused or not."""
    t = BeliefTracker(n_axes=1, half_fov_deg=30.0, response=_bare, scan_reach_deg=20.0,
                      link_margin_db=0.7)
    t.start_from(1.0, [2.0], 1.0)
    t._d1_prior_weight = 0.0
    t._d1 /= 10.0
    s = math.sqrt(t.var[0])
    view = t.in_view_deg - 2.0 * s
    assert view == pytest.approx(18.0, abs=0.1)
    e = t.G[0] - t.mean[0]

    def far():
        return abs(e + t.scan_deg(0)[0])

    def read(level, n=belief.MARGIN_LEVEL_PERIODS):
        for k in range(n):
            psi = 20.0 * math.cos(2.0 * math.pi * k / 8)
            t._take_margin(Reading(v_d=level * math.cos(math.radians(psi)),
                                   psi_deg=(psi, 0.0)), True)
    assert t.present_margin_db() == 0.7  # the margin told until a window is whole
    read(1.0)
    assert t.present_margin_db() == pytest.approx(0.7, abs=1e-4)  # the table's step
    for refused in (False, True):
        t.move_decided(not refused)
        assert far() == pytest.approx(view, abs=1e-6)
    read(10.0 ** (-0.02), belief.MARGIN_LEVEL_PERIODS - 1)
    # the window slides: 15 of its 16 samples 0.2 dB down
    assert t.present_margin_db() == pytest.approx(0.7 - 0.2 * 15 / 16, abs=1e-4)
    t._take_margin(Reading(v_d=0.0), False)
    read(10.0 ** (-0.02), belief.MARGIN_LEVEL_PERIODS - 1)  # after the dark, not yet whole
    assert t.present_margin_db() == pytest.approx(0.7 - 0.2 * 15 / 16, abs=1e-4)
    read(10.0 ** (-0.02), 1)
    assert t.present_margin_db() == pytest.approx(0.5, abs=1e-4)
    t.move_decided(True)
    assert not t.move_refused
    assert far() == pytest.approx(math.degrees(math.acos(10.0 ** (-0.05))) - 2.0 * s,
                                  abs=0.02)
    t.move_decided(False)
    assert t.move_refused
    assert far() == pytest.approx(10.0, abs=1e-9)
    read(10.0 ** (-0.08))  # the margin now -0.1 dB: the link down wherever the circle points
    assert t.present_margin_db() == pytest.approx(-0.1, abs=1e-4)
    assert far() == pytest.approx(view, abs=1e-6)


def test_a_small_margin_keeps_the_circle_to_what_the_margin_less_its_reading_error_keeps():
    """The circle weighed against a small margin (``BeliefTracker._small_margin_cap_deg``):
    while the supervisor refuses the moves the circle informs, a margin m read positive by more
    than its reading error e keeps the believed bearing (here on the axis) within the angle
    whose pointing loss is m - e: told 0.002 dB (fresh18's s11; e 0 for the margin told), acos
    10^-0.0002 = 1.7387 deg by hand (the table's last angle before it, its loss within the
    margin), not the first-light turn's 10 deg (0.066 dB: the data link down on 3 of 4 of the
    turn's samples); moves made, the 10 deg floor as before. The reading's error by hand: two
    windows of samples alternating +-d about their level (std d sqrt(16/15), over sqrt 16), 2
    standard errors of their difference, 0.0317 dB for d = 0.01 nepers; a margin read at
    +0.02 dB, within it, leaves the rule as it was (the 10 deg floor while refused: a circle of
    0 there walked the paper's photodiode off, the test below); read at +0.05 dB, the angle
    that keeps 0.05 - e; a margin not positive (-0.01 and -0.2 dB) leaves the view's bound,
    refused or not, as before (the data link down aligned)."""
    t = BeliefTracker(n_axes=1, half_fov_deg=30.0, response=_bare, scan_reach_deg=20.0,
                      link_margin_db=0.002)
    t.start_from(1.0, [0.0], 1.0)  # the believed bearing on the axis
    t._d1_prior_weight = 0.0
    t._d1 /= 10.0
    s = math.sqrt(t.var[0])
    view = t.in_view_deg - 2.0 * s
    e = t.G[0] - t.mean[0]
    step = float(t._theta[1] - t._theta[0])  # the response table's angle step

    def far():
        return abs(e + t.scan_deg(0)[0])

    def keeps(margin_db):
        by_hand = math.degrees(math.acos(10.0 ** (-margin_db / 10.0)))
        assert by_hand - step <= far() <= by_hand
        assert -10.0 * math.log10(math.cos(math.radians(far()))) <= margin_db

    assert math.degrees(math.acos(10.0 ** -0.0002)) == pytest.approx(1.7387, abs=1e-4)
    t.move_decided(False)
    assert t.move_refused and t.margin_error_db() == 0.0
    keeps(0.002)
    t.move_decided(True)
    assert far() == pytest.approx(10.0, abs=1e-9)  # moves made: the floor, as before

    d = 0.01  # each sample's log level +-d about the window's mean

    def read(level_db):
        for k in range(belief.MARGIN_LEVEL_PERIODS):
            psi = 20.0 * math.cos(2.0 * math.pi * k / 8)
            v = 10.0 ** (level_db / 10.0) * math.exp(d if k % 2 else -d)
            t._take_margin(Reading(v_d=v * math.cos(math.radians(psi)), psi_deg=(psi, 0.0)),
                           True)
    read(0.0)
    assert t.margin_error_db() == 0.0  # the first window is the margin told's
    read(0.018)
    n = belief.MARGIN_LEVEL_PERIODS
    err = 2.0 * (10.0 / math.log(10.0)) * math.sqrt(2.0 * d * d * n / (n - 1) / n)
    assert err == pytest.approx(0.0317, abs=1e-4)
    assert t.margin_error_db() == pytest.approx(err, rel=1e-3)
    assert t.present_margin_db() == pytest.approx(0.02, abs=1e-4)
    for refused in (False, True):
        t.move_decided(not refused)
        assert far() == pytest.approx(10.0, abs=1e-9)
    read(0.048)
    assert t.present_margin_db() == pytest.approx(0.05, abs=1e-4)
    t.move_decided(False)
    keeps(t.present_margin_db() - t.margin_error_db())
    for level in (-0.012, -0.202):
        read(level)
        assert t.present_margin_db() == pytest.approx(0.002 + level, abs=1e-4)
        for refused in (False, True):
            t.move_decided(not refused)
            assert far() == pytest.approx(view, abs=1e-6)


def test_the_supervisor_tells_the_belief_whether_it_made_the_move():
    """``Supervisor.command`` tells the tracker (``move_decided``) after each controlled period:
    refused (a gated hold, the period's state HELD) or made."""
    seen = []
    command = Supervisor.command

    def commanded(self, tick, rate_now_deg):
        u = command(self, tick, rate_now_deg)
        if tick.drive == CONTROL and isinstance(self.tracker, BeliefTracker):
            seen.append((self.tracker.move_refused, self.state == HELD))
        return u
    Supervisor.command = commanded
    try:
        uwoc_mj.simulate(FIRST_LIGHT)
    finally:
        Supervisor.command = command
    assert seen and all(refused == held for refused, held in seen)
    assert {held for _, held in seen} == {True, False}


def test_a_link_whose_budget_does_not_close_keeps_a_still_transmitter_in_calm_water():
    """The paper's bare photodiode 99 deg off a still transmitter in calm water, 8 s: its
    budget 0.01 dB short aligned (the data link never up). With the circle held to the
    first-light turn's 10 deg for want of a margin, the belief walked the axis 1.6 -> 11.7
    deg off after finding it; with no margin to keep the circle is the view's and the axis
    stays within 5 deg over the last 4 s (3.3)."""
    s = scenario(duration_s=8.0, water={"current_m_s": [0.0, 0.0, 0.0]},
                 transmitter={"drift": {"kind": "none"}},
                 receiver={"initial_pan_deg": -99.0}, estimator={"kind": "belief"})
    run = Run(s)
    assert run.loop.receiver.pointing.supervisor.tracker.link_margin_db < 0.0
    tr = run.simulate()
    phi = np.degrees(tr.column("phi_rad"))
    late = tr.column("t_s") >= 4.0
    assert np.max(np.abs(phi[late])) < 5.0


def test_under_fading_that_swamps_the_turn_the_circle_is_the_first_light_turns():
    """Where a turn cannot carry the bearing against the fading (turn_snr below
    PULL_IN_TURN_SNR: the fading's D_m raised a hundredfold), the posterior's spread is no
    bound on its error: every point of the circle is at most a third of the 30 deg half field
    of view off the axis, whatever the posterior says, so a transmitter up to 20 deg off the
    axis stays in view (the whole 20 deg circle: 12 + 20 = 32 deg, past the stop)."""
    t = _believing(1, [12.0], 1.0)
    t._d1 *= 100.0
    assert t.turn_snr() < belief.PULL_IN_TURN_SNR
    assert t.scan_deg(0) == pytest.approx((10.0, 0.0), abs=1e-12)
    assert t.scan_deg(4) == pytest.approx((-10.0, 0.0), abs=1e-12)
    two = _believing(2, [9.0, -7.0], 1.0)
    two._d1 *= 100.0
    for k in range(8):
        w = 2.0 * math.pi * k / 8
        assert two.scan_deg(k) == pytest.approx((10.0 * math.cos(w), 10.0 * math.sin(w)),
                                                abs=1e-12)


def test_before_the_fading_is_measured_the_circle_is_the_first_light_turns():
    """Just after a fit, before a turn of samples has measured the fading, the turn signal
    is the fading prior's (0.19 here, above PULL_IN_TURN_SNR), not the link's: the far
    point is a third of the half field of view off the axis (10 deg), as under a fading that
    swamps the turn; once measured, the posterior's pull-in (under that fading three stds:
    rho = 30 - 18 = 12 deg, the believed error itself, so the far point stays on the axis)."""
    t = _believing(1, [12.0], 1.0, measured=False)
    assert t.turn_snr() >= belief.PULL_IN_TURN_SNR
    assert t.scan_deg(0) == pytest.approx((10.0, 0.0), abs=1e-12)
    t._d1_prior_weight = 0.0
    assert t.scan_deg(0)[0] == pytest.approx(0.0, abs=0.15)


def test_the_pulled_in_point_is_the_farthest_along_its_ray_that_stays_within_rho():
    """Two axes, the transmitter believed (9, -7) deg off just after a fit (std 6 deg): at
    every point of the turn, t (the share of the circle's point kept) is the largest of a
    fine grid over [0, 1] with |e + t psi| <= rho, found by brute force."""
    t = _believing(2, [9.0, -7.0], 1.0)
    e = np.array([t.G[a] - t.mean[a] for a in range(2)])
    rho = t.in_view_deg - t.far_side_sigmas(t.turn_snr()) * math.sqrt(max(t.var))
    grid = np.linspace(0.0, 1.0, 200001)
    pulled = 0
    for k in range(8):
        w = 2.0 * math.pi * k / 8
        circle = t.amplitude_deg * np.array([math.cos(w), math.sin(w)])
        psi = np.array(t.scan_deg(k))
        kept = float(np.dot(psi, circle) / np.dot(circle, circle))
        inside = np.hypot(*(e[:, None] + grid * circle[:, None])) <= rho
        assert kept == pytest.approx(float(grid[inside].max()), abs=1e-5)
        pulled += kept < 1.0
    assert pulled >= 2  # the far side of the turn is pulled in, the near side is not


def test_the_fit_turns_on_a_third_of_the_field_where_the_axis_sees_the_transmitter():
    """The supervisor's fit: with the first sample lit (the transmitter in view of the axis,
    as a still gimbal keeps it) the turn's radius is a third of the 30 deg half field of view,
    10 deg; with it dark, the whole 20 deg (a transmitter beyond the axis's view is found by
    the far side)."""
    radii = {}
    for lit in (True, False):
        t = BeliefTracker(n_axes=1, half_fov_deg=30.0, response=_bare, scan_reach_deg=20.0)
        sup = Supervisor(t, make_tracker_controllers(t), None, n_axes=1, half_fov_deg=30.0,
                         response=_bare, rate_limit_deg=27.5, search_after_periods=20,
                         fit_periods=8, fit_at_start=True)
        v = 1.0 if lit else 0.0
        sup.tick(Reading(v_d=v), lit, [0.0], [0.0], [0.0], 1e-6)
        assert sup.state == FIT
        radii[lit] = max(abs(sup.scan_deg(k)[0]) for k in range(1, 8))
    assert radii == {True: pytest.approx(10.0), False: pytest.approx(20.0)}


#: A 0.15 W Lambertian LED 3.8 m off in coastal water, the bare photodiode on the pan axis
#: started 17 deg off the transmitter, the belief tracker: with the whole 20 deg circle the
#: first-light turn's far side looks 37 deg off, past the field stop, three periods.
FIRST_LIGHT = {"seed": 354, "duration_s": 8.0, "water": {"preset": "coastal"},
               "transmitter": {"position_m": [3.8, 0.0, 2.0], "wavelength_nm": 540.0,
                               "beam": "lambertian", "half_power_angle_deg": 26.0,
                               "optical_power_w": 0.15},
               "receiver": {"optics": "bare", "axes": ["pan"], "initial_pan_deg": -17.0},
               "channel": {"model": "physical"}, "estimator": {"kind": "belief"},
               "controller": {"kind": "lqr"}}


def test_a_bare_photodiode_stays_in_view_as_a_still_gimbal_does_and_still_centres():
    """The still gimbal keeps the transmitter in view the whole run; the tracked one does too
    (the full circle's first-light turn would be out three periods of 80), and its pointing
    error comes from 17 deg to within 3 deg over the last second."""
    still = uwoc_mj.simulate(FIRST_LIGHT, overrides=STILL_GIMBAL).trace
    assert np.all(still["pointing_loss_db"] < 10.0)
    tr = uwoc_mj.simulate(FIRST_LIGHT).trace
    assert int(np.sum(tr["pointing_loss_db"] >= 10.0)) == 0
    phi_deg = np.degrees(tr["phi_rad"])
    assert abs(phi_deg[0]) > 16.0
    assert np.max(np.abs(phi_deg[-10:])) < 3.0


#: A new user's link (docs/trackers.md, "a new user's bare photodiode under fading"): the
#: shipped LED and bare photodiode 4.8 m apart, a 0.5 m sway over 15 s, sigma_I^2 = 0.3 with
#: a 0.3 s coherence, started 8 deg off; seed 1 to 26 s.
NEW_USER_FADING = {"name": "t1_bare_turb", "duration_s": 26.0, "seed": 1,
                   "transmitter": {"drift": {"kind": "sway", "amplitude_m": [0.0, 0.5, 0.0],
                                             "period_s": 15.0}},
                   "receiver": {"initial_pan_deg": 8.0},
                   "channel": {"model": "physical", "scintillation_index": 0.3,
                               "coherence_time_s": 0.3},
                   "estimator": {"kind": "belief"}}


def test_a_fit_read_on_the_fadings_side_does_not_carry_the_circle_past_the_stop():
    """The first tracked sample after a fit, 24 s in: the fit put the transmitter 5 deg to
    one side with std 7.9 deg (truth 11 deg to the other), the fading not yet measured; the
    posterior's pull-in (to 30 - 2 x 7.9 deg of the believed bearing) sent the circle's far
    point to 19.2 deg, 30.5 deg off the transmitter: out of view one period where the still
    gimbal keeps it in view. The first-light turn's radius keeps it in view."""
    still = uwoc_mj.simulate(NEW_USER_FADING, overrides=STILL_GIMBAL).trace
    assert np.all(still["in_view"] == 1)
    tr = uwoc_mj.simulate(NEW_USER_FADING).trace
    assert np.all(tr["in_view"] == 1)


def _at_rest(t: BeliefTracker, n: int) -> None:
    """n periods of a gimbal at rest (u and its rate 0: a hold), a coast each."""
    for _ in range(n):
        t.coast([0.0] * t.n_axes, [0.0] * t.n_axes)


def _at_rest_lit(t: BeliefTracker, n: int, log_v: float = 0.0) -> None:
    """n periods of a gimbal at rest with a lit sample of log V ``log_v`` each: the level
    window and the hold's decision as a step makes them (the posterior left as it is)."""
    for _ in range(n):
        t._g_next = [0.0] * t.n_axes
        t._take_level(math.exp(log_v))
        t._hold_still()


def test_held_a_turn_under_the_channels_fading_the_gimbal_is_a_still_gimbal():
    """A fading that swamps the turn (turn_snr below PULL_IN_TURN_SNR: D_m raised a
    hundredfold), all of it the white part a turn's trend cannot take out (white_turn_snr
    below FADING_INFLATION_TURN_SNR): once the gimbal has been at rest a whole turn
    (HELD_STILL_PERIODS) with the light steadily (HOLD_LEVEL_PERIODS lit samples in a row;
    dark ones, coasts, do not count), the circle is at rest on the axis and every move is
    refused, a move the posterior supported a period before too; the circle and the gate are
    back the first period the gimbal turns, and once the turn's signal over D_m rises to the
    hold's release (HOLD_RELEASE_TURN_SNR)."""
    t = _believing(1, [12.0], 8.0, hold_still=True)
    t._d1 *= 100.0
    t.white = 0.5 * t._d1
    assert t.turn_snr() < belief.PULL_IN_TURN_SNR
    assert t.white_turn_snr() < belief.FADING_INFLATION_TURN_SNR
    _at_rest(t, 3 * belief.HELD_STILL_PERIODS)  # at rest, but dark: no level to hold on
    assert not t.held_still
    _at_rest_lit(t, belief.HOLD_LEVEL_PERIODS - 1)
    assert not t.held_still
    assert t.scan_deg(0) == pytest.approx((10.0, 0.0), abs=1e-12)
    assert t.supports_move([-12.0], [0.0])  # towards the posterior's mean: let through
    _at_rest_lit(t, 1)
    assert t.held_still
    assert all(t.scan_deg(k) == (0.0, 0.0) for k in range(belief.POINTS_PER_CIRCLE))
    assert not t.supports_move([-12.0], [0.0])
    _at_rest(t, 3 * belief.HELD_STILL_PERIODS)
    assert t.held_still and not t.supports_move([-12.0], [0.0])
    t.coast([1.0], [0.0])  # the gimbal turns over the coming period (a search's step)
    assert not t.held_still
    assert t.scan_deg(0) == pytest.approx((10.0, 0.0), abs=1e-12)
    _at_rest_lit(t, belief.HOLD_LEVEL_PERIODS)
    assert t.held_still
    t._d1 /= 200.0  # the turn's signal back above the hold's release
    assert t.turn_snr() >= belief.HOLD_RELEASE_TURN_SNR
    _at_rest_lit(t, 1)
    assert not t.held_still
    # Two axes alike.
    two = _believing(2, [9.0, -7.0], 8.0, hold_still=True)
    two._d1 *= 100.0
    two.white = 0.5 * two._d1
    _at_rest_lit(two, belief.HOLD_LEVEL_PERIODS)
    assert two.held_still and two.scan_deg(2) == (0.0, 0.0)


def test_a_hold_is_let_go_where_the_level_stays_fallen_and_not_made_again_until_it_moves():
    """Held on a level window of log V 0 (its mean the reference), D_2m d: a window whose mean
    is 2.9 sqrt(d) lower, or a rise, keeps the hold; a fall past 3 sqrt(d) that lasts under
    HOLD_FALL_PERIODS periods (a deep fade) keeps it; one that lasts HOLD_FALL_PERIODS in a
    row lets it go (the transmitter's own level trends: it moves away). At rest, whatever the
    level, it is not held again until the gimbal has turned; then a window at rest holds it
    on that window's level."""
    t = _believing(1, [12.0], 8.0, hold_still=True)
    t._d1 *= 100.0
    t.white = 0.5 * t._d1
    _at_rest_lit(t, belief.HOLD_LEVEL_PERIODS)
    assert t.held_still
    sigma = math.sqrt(t._dm)
    n, fall = belief.HOLD_LEVEL_PERIODS, belief.HOLD_FALL_PERIODS
    _at_rest_lit(t, 5 * n, 10.0 * sigma)
    _at_rest_lit(t, 5 * n, -2.9 * sigma)
    assert t.held_still
    # -4 sqrt(d) after a window of -2.9: the window's mean is under -3 from the 2nd period
    # ((n - 2) 2.9 + 2 x 4 > 3 n), so the fall has lasted HOLD_FALL_PERIODS at the
    # (fall + 1)th. A fade first: fall - 6 periods at -4 and back to 0, the window's mean
    # under -3 for its first 4 (4 (n - 4) > 3 n), 27 in all; the count starts again.
    _at_rest_lit(t, fall - 6, -4.0 * sigma)
    _at_rest_lit(t, n, 0.0)
    assert t.held_still
    _at_rest_lit(t, n, -2.9 * sigma)
    _at_rest_lit(t, fall, -4.0 * sigma)
    assert t.held_still
    _at_rest_lit(t, 1, -4.0 * sigma)
    assert not t.held_still
    assert t.scan_deg(0) == pytest.approx((10.0, 0.0), abs=1e-12)
    _at_rest_lit(t, belief.HOLD_SETTLE_PERIODS)  # the settle after a hold (its own test)
    assert t.supports_move([-12.0], [0.0])
    _at_rest_lit(t, 5 * n, 0.0)
    assert not t.held_still
    t.coast([1.0], [0.0])  # the gimbal turns
    _at_rest_lit(t, n, -4.0 * sigma)
    assert t.held_still  # held on the new level: -4 sqrt(d) is its reference
    _at_rest_lit(t, 2 * fall, -6.9 * sigma)
    assert t.held_still
    _at_rest_lit(t, 2 * fall, -7.1 * sigma)
    assert not t.held_still


def test_a_hold_let_go_refuses_every_move_until_the_circle_has_turned_once():
    """Let go (the turn's signal at HOLD_RELEASE_TURN_SNR, or the level fallen), the circle is
    back at once but every move is refused for HOLD_SETTLE_PERIODS periods more, a whole turn
    of it: the rest left the supervisor's test against the light no turn to test and the
    posterior no bearing. Then the gate decides as before the hold. A hold ended because the
    gimbal turns (the supervisor's search or slew) has no settle: the gate is not asked then."""
    t = _believing(1, [12.0], 8.0, hold_still=True)
    assert t.supports_move([-12.0], [0.0])  # towards the posterior's mean: supported
    t._d1 *= 100.0
    t.white = 0.5 * t._d1
    _at_rest_lit(t, belief.HOLD_LEVEL_PERIODS)
    assert t.held_still
    d1 = t._d1
    t._d1 = t.turn_signal() / (1.01 * belief.HOLD_RELEASE_TURN_SNR)
    _at_rest_lit(t, 1)
    assert not t.held_still and t.settling == belief.HOLD_SETTLE_PERIODS
    refused = []
    for _ in range(belief.HOLD_SETTLE_PERIODS + 2):
        refused.append(not t.supports_move([-12.0], [0.0]))
        _at_rest_lit(t, 1)
    assert refused == [True] * belief.HOLD_SETTLE_PERIODS + [False, False]
    # Ended by the gimbal's own turn: no settle.
    t._d1 = d1
    t.coast([1.0], [0.0])
    _at_rest_lit(t, belief.HOLD_LEVEL_PERIODS)
    assert t.held_still
    t.coast([1.0], [0.0])
    assert not t.held_still and t.settling == 0


def test_off_the_axis_it_started_on_the_gimbal_is_not_held_as_a_still_gimbal():
    """Told the supervisor turned the gimbal off the axis it started on (a search, a slew, a
    fit that found the light off it: ``left_still_axis``), the belief lets a hold go and
    makes none again, however long at rest under the fading: a still gimbal keeps the axis
    it started on, and only there is it the reference (its light)."""
    t = _believing(1, [12.0], 8.0, hold_still=True)
    t._d1 *= 100.0
    t.white = 0.5 * t._d1
    _at_rest_lit(t, belief.HOLD_LEVEL_PERIODS)
    assert t.held_still and not t.left_start
    t.left_still_axis()
    assert not t.held_still and t.left_start
    _at_rest_lit(t, 10 * belief.HOLD_LEVEL_PERIODS)
    t.start_from(1.0, [12.0], 8.0)  # a fit does not bring it back
    t._d1_prior_weight = 0.0
    _at_rest_lit(t, 10 * belief.HOLD_LEVEL_PERIODS)
    assert not t.held_still and t.supports_move([-12.0], [0.0])


def test_a_gimbal_turned_off_its_start_by_tracking_is_not_held():
    """The rates read over the periods tracked (``travel_deg``) turn the gimbal off the axis
    it started on: within HOLD_TRAVEL_FOVS half fields of view (3 deg here) a hold is made,
    beyond it not, and back within it again."""
    t = _believing(1, [12.0], 8.0, hold_still=True)
    t._d1 *= 100.0
    t.white = 0.5 * t._d1
    limit = belief.HOLD_TRAVEL_FOVS * t.hf
    t.coast([0.0], [0.6 * limit])  # the gimbal turned by 0.6 of the limit (a period's rate)
    assert t.travel_deg == [pytest.approx(0.6 * limit)]
    _at_rest_lit(t, belief.HOLD_LEVEL_PERIODS)
    assert t.held_still
    t.coast([0.0], [0.6 * limit])  # 1.2 of it
    _at_rest_lit(t, 10 * belief.HOLD_LEVEL_PERIODS)
    assert not t.held_still
    t.coast([0.0], [-0.4 * limit])  # 0.8 of it
    _at_rest_lit(t, belief.HOLD_LEVEL_PERIODS)
    assert t.held_still


def test_a_hold_is_let_go_at_twice_the_turn_signal_it_was_made_under():
    """Made under turn_snr < PULL_IN_TURN_SNR, a hold is kept while the turn's signal over
    D_m stays under HOLD_RELEASE_TURN_SNR (twice it) and let go once it reaches it."""
    t = _believing(1, [12.0], 8.0, hold_still=True)
    t._d1 *= 100.0
    t.white = 0.5 * t._d1
    _at_rest_lit(t, belief.HOLD_LEVEL_PERIODS)
    assert t.held_still
    d1 = t._d1
    t._d1 = t.turn_signal() / (1.5 * belief.PULL_IN_TURN_SNR)  # turn_snr 0.15
    _at_rest_lit(t, 3 * belief.HOLD_LEVEL_PERIODS)
    assert t.held_still
    t._d1 = t.turn_signal() / (1.01 * belief.HOLD_RELEASE_TURN_SNR)
    _at_rest_lit(t, 1)
    assert not t.held_still
    t._d1 = d1  # under PULL_IN_TURN_SNR again: a turn at rest holds it again
    _at_rest_lit(t, belief.HELD_STILL_PERIODS)
    assert t.held_still


def test_the_supervisor_tells_the_belief_when_it_leaves_the_still_axis():
    """Embodied, 8 s: the paper's bare photodiode started 99 deg off (outside the view: the
    fit finds nothing, the search turns the gimbal) is told; FIRST_LIGHT, started 17 deg
    off (the fit's first sample lit, no search, no slew), is not."""
    outside = scenario(duration_s=8.0, water={"current_m_s": [0.0, 0.0, 0.0]},
                       transmitter={"drift": {"kind": "none"}},
                       receiver={"initial_pan_deg": -99.0},
                       estimator={"kind": "belief", "hold_still": True})
    told = {}
    for name, s in (("outside", outside),
                    ("inside", from_dict({**FIRST_LIGHT, "estimator": {
                        "kind": "belief", "hold_still": True}}, "first_light"))):
        run = Run(s)
        tracker = run.loop.receiver.pointing.supervisor.tracker
        assert not tracker.left_start
        run.simulate()
        told[name] = tracker.left_start
    assert told == {"outside": True, "inside": False}


def test_a_fading_that_is_the_transmitters_walk_keeps_the_circle_and_the_gate():
    """The same D_m, but a walk (no white part, then one under the turn's signal: a moving
    transmitter's beam, a gain that the turn's trend takes out, white_turn_snr at least
    FADING_INFLATION_TURN_SNR): at rest for many turns the gimbal is not held as a still
    gimbal; the circle keeps the first-light turn's 10 deg and the gate decides as it did."""
    t = _believing(1, [12.0], 8.0, hold_still=True)
    t._d1 *= 100.0
    t.white = 0.0
    assert t.turn_snr() < belief.PULL_IN_TURN_SNR and t.white_turn_snr() == math.inf
    _at_rest_lit(t, 10 * belief.HELD_STILL_PERIODS)
    assert not t.held_still
    assert t.scan_deg(0) == pytest.approx((10.0, 0.0), abs=1e-12)
    assert t.supports_move([-12.0], [0.0])
    t.white = 0.9 * t.turn_signal()  # 2 w = 1.8 |h|^2: a turn still says half its signal
    assert t.white_turn_snr() >= belief.FADING_INFLATION_TURN_SNR
    _at_rest_lit(t, belief.HOLD_LEVEL_PERIODS)
    assert not t.held_still
    # A lens's circle rides its edge: never held this way.
    lens = BeliefTracker(n_axes=1, half_fov_deg=3.0, response=_lens, scan_reach_deg=5.0,
                         hold_still=True)
    lens.start_from(1.0, [0.5], 0.5)
    lens._d1_prior_weight = 0.0
    lens._d1 *= 1e4
    lens.white = 0.5 * lens._d1
    _at_rest_lit(lens, 10 * belief.HELD_STILL_PERIODS)
    assert not lens.held_still


#: Zoo seed 2030's case 128 (a tuning case of benchmarks/zoo_turbulence.py), its first 8 s:
#: the bare photodiode on the pan axis started 16.7 deg off a transmitter swaying 1.23 m at
#: 9.9 m under scintillation (sigma_I^2 0.149, 1.77 s coherence). The gimbal turns twice
#: towards it (1.6 s, 2.3 s), then the gate holds it while the sway carries the transmitter
#: 21 deg off the axis; main at 89941c2 kept the 10 deg circle there and its far point was
#: out of view 3 periods (6.3-6.5 s) where the still gimbal kept the light.
SWAY_UNDER_FADING = {
    "name": "zoo_2030_128", "seed": 635, "duration_s": 8.0,
    "water": {"preset": "pure_sea", "current_m_s": [0.0, 0.0, 0.0],
              "surface_z_m": 28.6215079573084},
    "transmitter": {"position_m": [9.903930433745955, 0.0, 2.0],
                    "wavelength_nm": 540.88246681087, "beam": "lambertian",
                    "half_power_angle_deg": 19.899225720146823,
                    "optical_power_w": 0.1431077667522019,
                    "drift": {"kind": "sway", "amplitude_m": [0.0, 1.2275907003043467, 0.0],
                              "period_s": 8.492764162304924}},
    "receiver": {"optics": "bare", "axes": ["pan"], "initial_pan_deg": 16.72434751829743},
    "channel": {"model": "physical", "scintillation_index": 0.1491053284025426,
                "coherence_time_s": 1.7655793241824984},
    "estimator": {"kind": "belief", "hold_still": True}, "controller": {"kind": "lqr"},
}


def test_a_gimbal_held_under_the_channels_fading_is_in_view_as_the_still_gimbal():
    """SWAY_UNDER_FADING: in view all 8 s, as the still gimbal; the gimbal is held (the
    trace's lock_state HELD_STILL) with the scan stage at rest for the periods main lost."""
    still = uwoc_mj.simulate(SWAY_UNDER_FADING, overrides=STILL_GIMBAL).trace
    assert np.all(still["in_view"] == 1)
    tr = uwoc_mj.simulate(SWAY_UNDER_FADING).trace
    assert np.all(tr["in_view"] == 1)
    lost_on_main = (tr["t_s"] > 6.25) & (tr["t_s"] < 6.55)
    assert lost_on_main.sum() == 3
    assert np.all(np.abs(tr["psi_rad"][lost_on_main]) < 1e-5)  # the stage at rest (10 deg: 0.17)
    assert np.all(tr["lock_state"][lost_on_main] == HELD_STILL)  # held for the still gimbal
    # Off by default (a walk held still is not followed: docs/trackers.md): as main then.
    default = uwoc_mj.simulate(SWAY_UNDER_FADING,
                               overrides={"estimator.hold_still": False}).trace
    assert np.sum(default["in_view"][lost_on_main] == 0) == 3


def test_the_hold_is_off_unless_asked():
    """A tracker made without the key never holds the gimbal as a still gimbal, whatever
    the fading: the circle keeps its turn."""
    t = _believing(1, [12.0], 8.0)
    t._d1 *= 100.0
    t.white = 0.5 * t._d1
    _at_rest_lit(t, 3 * belief.HOLD_LEVEL_PERIODS)
    assert not t.held_still and t.supports_move([-12.0], [0.0])


@pytest.mark.parametrize("name", ["belief_lens.toml", "quadrant.toml"])
def test_a_lens_or_a_quadrant_never_holds_whatever_the_key(name):
    """The hold is the bare photodiode's (``can_hold_still``): a lens's circle rides its edge
    and a quadrant detector has none, so with the key at its default (true) or set, the
    tracker is one that never holds (``may_hold_still`` off: no lock_state 5 to mark) and
    the run says nothing of it; on the bare photodiode the key holds as asked, and false
    turns it off."""
    import warnings

    import uwoc_mj.scenario as sc
    from uwoc_mj.resources import scenarios_dir

    assert BeliefTracker.Config().hold_still is True  # the default
    for value in (None, True):
        keys = {"estimator.kind": "belief"}
        if value is not None:
            keys["estimator.hold_still"] = value
        s = sc.with_dotted(sc.load(scenarios_dir() / name), keys)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            tracker = Run(s).loop.receiver.pointing.supervisor.tracker
        assert not tracker.can_hold_still and not tracker.may_hold_still
    for value in (True, False):
        bare = from_dict({**FIRST_LIGHT, "estimator": {"kind": "belief", "hold_still": value}},
                         "first_light")
        tracker = Run(bare).loop.receiver.pointing.supervisor.tracker
        assert tracker.can_hold_still and tracker.may_hold_still is value
