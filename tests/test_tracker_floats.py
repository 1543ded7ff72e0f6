"""The trackers' per-period exports in floats: the same numbers as the arrays they replace."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from uwoc_mj.resources import find_scenario
from uwoc_mj.scenario import from_dict
from uwoc_mj.tracking.bearing_ekf import _floats
from uwoc_mj.tracking.control import StateFeedback
from uwoc_mj.tracking.supervisor import CONTROL, Tick
from uwoc_mj.tracking.target_motion import _quadratic

#: One scenario per shipped tracker kind and axis count.
SCENARIOS = ["default", "two_axis", "quadrant", "tracking_sway", "laser_narrow_fov"]


def _ran(name: str, duration_s: float = 3.0):
    """The receiver's end of scenario ``name`` after ``duration_s`` of its closed loop."""
    from uwoc_mj.runner import Run

    path = find_scenario(name)
    s = from_dict(tomllib.loads(path.read_text()) | {"duration_s": duration_s}, str(path))
    loop = Run(s).loop
    loop.run()
    return loop.receiver


def _x_by_hand(f) -> list[float]:
    """A bearing filter's x from its z (bearing_ekf's module docstring): [x1, phi, g_next -
    omega per axis, then omega, (alpha) per axis]."""
    z = f.z.tolist()
    head = [f.x1_of_gain(z[0])]
    tail = []
    for a, i in enumerate(f.i_phi):
        head += [z[i], f._g_next[a] - z[i + 1]]
        tail += [z[i + 1]] + ([z[i + 2]] if f.order == 2 else [])
    return head + tail


@pytest.mark.parametrize("name", SCENARIOS)
def test_axis_floats_are_axis_views_numbers_bit_for_bit(name):
    end = _ran(name)
    tracker = end.tracker
    x = tracker.x
    for a in range(tracker.n_axes):
        want = tracker.axis_view(x, a).tolist()
        assert list(tracker.axis_floats(x, a)) == want
        assert list(tracker.axis_floats(x.tolist(), a)) == want
        assert all(type(v) is float for v in tracker.axis_floats(x, a))


@pytest.mark.parametrize("name", ["quadrant", "laser_narrow_fov"])
def test_a_bearing_filters_x_is_its_layout_from_z(name):
    f = _ran(name).tracker
    assert f.x.tolist() == _x_by_hand(f)
    if f.n_axes == 2:  # each axis's view: [x1, phi, phidot, omega, (alpha)] of that axis
        x = f.x.tolist()
        per = f.order
        for a in range(2):
            tail = 5 + a * per
            assert list(f.axis_floats(x, a)) == [x[0], x[1 + 2 * a], x[2 + 2 * a]] + x[
                tail:tail + per]


@pytest.mark.parametrize("name", SCENARIOS)
def test_the_supervisors_command_on_floats_is_the_command_on_arrays(name):
    end = _ran(name)
    supervisor = end.pointing.supervisor
    x = supervisor.tracker.x
    views = supervisor._views(x)
    rate = [0.01, -0.02][: supervisor.n_axes]
    assert all(type(v) is not np.ndarray for v in views)
    on_arrays = supervisor.command(Tick(x, CONTROL), rate)  # views taken from axis_view
    on_floats = supervisor.command(Tick(x, CONTROL, views), rate)
    assert on_floats == on_arrays
    assert all(type(u) is float for u in on_floats)


def test_a_non_finite_estimate_has_no_views():
    end = _ran("quadrant", 1.0)
    supervisor = end.pointing.supervisor
    x = supervisor.tracker.x
    assert supervisor._views(x) is not None
    x[3] = math.nan
    assert supervisor._views(x) is None


def test_state_feedback_sums_left_to_right_and_wants_one_gain_per_index():
    x = [0.0, 0.3, -1.7, 5.0, 2.5e-3]
    assert StateFeedback((0.1287, 0.5764)).command(x) == -(0.1287 * 0.3 + 0.5764 * -1.7)
    c = StateFeedback((0.2, 0.9, 3.0), (1, 2, 4))
    assert c.command(x) == -((0.2 * 0.3 + 0.9 * -1.7) + 3.0 * 2.5e-3)
    assert c.command(np.array(x)) == c.command(x)
    c4 = StateFeedback((0.2, 0.9, 3.0, 0.5), (1, 2, 3, 4))
    assert c4.command(x) == -(((0.2 * 0.3 + 0.9 * -1.7) + 3.0 * 5.0) + 0.5 * 2.5e-3)
    with pytest.raises(ValueError, match="one gain per index"):
        StateFeedback((0.1, 0.4, 1.0))


def test_quadratic_is_h_p_h_in_the_reference_order():
    rng = np.random.default_rng(3)
    for _ in range(200):
        n = int(rng.integers(2, 8))
        h = [float(v) if rng.uniform() < 0.6 else 0.0 for v in rng.normal(size=n)]
        a = rng.normal(size=(n, n))
        p = (a @ a.T).tolist()
        want = 0.0  # the rows' sums over the nonzero entries, each from 0, in order
        for i in range(n):
            if h[i]:
                want += h[i] * sum(p[i][j] * h[j] for j in range(n) if h[j])
        assert _quadratic(h, p) == want
        assert math.isclose(_quadratic(h, p), float(np.array(h) @ np.array(p) @ np.array(h)),
                            rel_tol=1e-9, abs_tol=1e-12)


def test_floats_gives_n_floats_from_what_the_end_and_a_user_pass():
    assert _floats((0.5, -1.0), 2) == (0.5, -1.0)
    assert _floats((0.5, -1.0), 1) == (0.5,)
    assert _floats([0.25], 1) == (0.25,)
    assert _floats(0.75, 2) == (0.75, 0.75)
    for given in ([1, 2], (np.float32(0.1), np.float32(0.2)), np.array([0.1, 0.2]), (3, 0.5)):
        got = _floats(given, 2)
        assert type(got) is tuple and all(type(v) is float for v in got)
        assert got == tuple(float(v) for v in np.asarray(given, dtype=float))
    assert _floats([0.5], 2) == (0.5, 0.5)  # one value applies to every axis
    assert _floats((0.1, 0.2, 0.3), 2) == (0.1, 0.2)


@pytest.mark.parametrize("n_axes", [1, 2])
def test_the_paper_trackers_scan_table_is_the_scan_functions(n_axes):
    """PaperTracker.scan_deg reads one cycle's table: the same floats as scan_angle_deg and
    two_axis_scan at every tick (negative ones too), the table made again when the sequence
    is replaced."""
    from uwoc_mj.tracking.paper_ekf import scan_angle_deg
    from uwoc_mj.tracking.paper_tracker import PaperTracker
    from uwoc_mj.tracking.two_axis_ekf import QUARTER_PERIOD_STEPS, two_axis_scan

    tracker = PaperTracker(n_axes=n_axes, scan_sequence=(-3, 1.5, 7, 0))
    for sequence in (tracker.scan_sequence, (2.0, -1.0, 4.5)):
        tracker.scan_sequence = sequence
        for k in range(-30, 90):
            expected = ((scan_angle_deg(sequence, k), 0.0) if n_axes == 1
                        else two_axis_scan(sequence, k, QUARTER_PERIOD_STEPS))
            got = tracker.scan_deg(k)
            assert got == expected and all(type(v) is float for v in got)


def test_floats_are_pairs_numbers_for_every_kind_of_value():
    """_floats against numpy's _pair on floats, ints, numpy scalars and arrays, alone or in
    tuples and lists of one to three: the same numbers, all Python floats, and the same
    refusal of too few values."""
    from uwoc_mj.tracking.bearing_ekf import _pair

    items = [0.5, -0.0, 2, np.float64(1.5), np.int64(3), math.inf]
    values = list(items) + [np.array([0.25, -1.0]), np.array(0.5)]
    for a in items:
        for b in items:
            values += [(a,), [a], (a, b), [a, b], (a, b, 0.75), [b, a, 1]]
    for v in values:
        for n in (1, 2):
            got = _floats(v, n)
            assert got == tuple(_pair(v, n).tolist())
            assert type(got) is tuple and all(type(x) is float for x in got)
    for n in (1, 2):
        with pytest.raises(ValueError):
            _floats((), n)
    with pytest.raises(ValueError):
        _pair((), 1)


@pytest.mark.parametrize("n_axes", [1, 2])
def test_target_motion_scan_table_is_the_computed_scan(n_axes):
    """TargetMotionEKF.scan_deg reads a table of one cycle: at every tick (negative, past many
    cycles) the same floats as scan_pair computes from the sequence (paper_ekf.scan_angle_deg),
    and the table is made again when the sequence or the tilt's phase is replaced."""
    from uwoc_mj.tracking.paper_ekf import scan_angle_deg
    from uwoc_mj.tracking.target_motion import TargetMotionEKF, TargetMotionIMM

    f = TargetMotionEKF(n_axes=n_axes)
    ticks = list(range(-25, 200)) + [10**6 + 3]

    def by_hand(k):
        pan = scan_angle_deg(f.scan_sequence, k)
        tilt = scan_angle_deg(f.scan_sequence, k + f.tilt_phase_steps) if n_axes == 2 else 0.0
        return pan, tilt

    for k in ticks:
        assert f.scan_deg(k) == f.scan_pair(k) == by_hand(k)
        assert all(type(v) is float for v in f.scan_deg(k))
    f.scan_sequence = [1, -3.5, 7.25]  # a user's list of numbers: floats out, as before
    f.tilt_phase_steps = 2
    for k in ticks:
        assert f.scan_deg(k) == f.scan_pair(k) == by_hand(k)
        assert all(type(v) is float for v in f.scan_deg(k))
    assert f.scan_key() == ((1, -3.5, 7.25), 2)
    imm = TargetMotionIMM(n_axes=n_axes)
    assert [imm.scan_deg(k) for k in ticks] == [imm.models[0].scan_pair(k) for k in ticks]


@pytest.mark.parametrize("n_axes", [1, 2])
@pytest.mark.parametrize("revisit", [True, False])
def test_spiral_search_floats_are_its_numpy(n_axes, revisit):
    """SpiralSearch's offsets, rate commands and u in floats: numpy's numbers bit for bit
    (its _offset_numpy, _rate_numpy, _u_numpy), through the slew, the cycles, the clip at the
    rate limit (a nan kept, as np.clip keeps it), a tilt stop and the drift's fading."""
    from uwoc_mj.tracking.acquisition import SpiralSearch

    def same(a, b):
        a, b = np.asarray(a), np.asarray(b)
        assert a.dtype == b.dtype == np.float64 and a.shape == b.shape
        assert a.tobytes() == b.tobytes()

    cases = [dict(), dict(speed_deg=3.0, rate_limit_deg=1.7, max_tilt_deg=4.0),
             dict(pitch_deg=0.7, speed_deg=0.3, follow_rate=False, first_radius_deg=3.0)]
    for kwargs in cases:
        s = SpiralSearch(n_axes=n_axes, **kwargs)
        for centre, drift in [([0.0, 0.0], [0.0, 0.0]), ([2.7, -5.3], [0.31, -0.07]),
                              ([-0.4, 0.9], [3.9, -2.2])]:
            s.start_at(centre, drift, revisit=revisit)
            assert s._centre_drift() is not None  # the floats' path, not the reference's
            for j in list(range(-1, 400)) + [5000, 123457]:
                same(s.offset_deg(j), s._offset_numpy(j))
                same(s.rate_command(j), s._rate_numpy(j))
                for now in ([0.25, -1.5], (0.0, 3), [np.float64(0.1), -0.2]):
                    same(s.u_command(j, now), s._u_numpy(j, now))
            s.drift = np.array([math.nan] * n_axes)  # replaced: the floats follow
            same(s.rate_command(3), s._rate_numpy(3))
            assert np.isnan(s.rate_command(3)).all()
            s.start_at(centre, drift, revisit=revisit)
        same(s.u_command(2, np.array([0.5, 0.5])), s._u_numpy(2, np.array([0.5, 0.5])))


@pytest.mark.parametrize("n_axes", [1, 2])
def test_eq6_saturation_in_conditionals_is_min_max(n_axes):
    """BearingEKF._advance_floats' saturation of g + u (eq. 6), written as conditionals: the
    floats min(max(v, -lim), lim) gives (the same object where v is kept, a nan kept) and
    np.clip's numbers, at and beyond the limits, for zeros of either sign and infinities."""
    from uwoc_mj.tracking.quadrant import QuadrantKF

    f = QuadrantKF(response=np.tanh, response_slope=lambda x: 1 - np.tanh(x) ** 2)
    assert f.n_axes == 2
    f.n_axes = n_axes  # only the saturation's branch is read here (not started: no predict)
    f._started = False
    lim = f.rate_limit_deg
    values = [0.0, -0.0, 1.5, -1.5, lim, -lim, lim + 1e-9, -lim - 3.0, 1e300, -math.inf,
              math.inf, math.nan]
    for g0 in values:
        for u0 in (0.0, -0.0, 2.5, math.nan):
            g, u = (g0, -g0)[:n_axes], (u0, 0.25)[:n_axes]
            f._advance_floats(u, g)
            expected = tuple(min(max(a + b, -lim), lim) for a, b in zip(g, u, strict=True))
            got = f._g_next
            assert len(got) == n_axes and all(type(v) is float for v in got)
            for mine, theirs in zip(got, expected, strict=True):
                assert (math.isnan(mine) and math.isnan(theirs)) or (
                    mine == theirs and math.copysign(1.0, mine) == math.copysign(1.0, theirs))
            clipped = np.clip(np.add(g, u), -lim, lim)
            np.testing.assert_array_equal(np.array(got), clipped)
