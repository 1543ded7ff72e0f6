"""Lock and loss (tracking/supervisor.py): the first-light fit, the search's coverage, and the
supervisor acquiring, losing and finding the transmitter again in the embodied loop."""

import math
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from helpers import scenario

import uwoc_mj
from uwoc_mj.tracking.acquisition import SpiralSearch
from uwoc_mj.tracking.supervisor import FitSample, ResponseTable, _median, fit_first_light


def _lens(half_fov_deg=2.0, edge_deg=0.6):
    """A defocused lens's relative response: 1 out to hf - edge, falling linearly to 0 at
    hf + edge (a stand-in with the same shape as the embodied lens's)."""
    def g(theta):
        return float(np.clip((half_fov_deg + edge_deg - theta) / (2 * edge_deg), 0.0, 1.0))
    return g


def _circle_samples(phi, x1, g, radius, n=8, noise=0.0, rng=None, gimbal=(0.0, 0.0)):
    out = []
    for j in range(n):
        w = 2 * math.pi * j / n
        psi = (radius * math.cos(w), radius * math.sin(w))
        theta = math.hypot(phi[0] + psi[0], phi[1] + psi[1])
        v = x1 * g(theta) + (rng.normal() * noise if rng is not None else 0.0)
        out.append(FitSample(v_d=max(v, 0.0), psi_deg=psi, gimbal_deg=gimbal, qpd=None,
                             variance=max(noise, 1e-4) ** 2))
    return out


@pytest.mark.parametrize("phi", [(0.3, -0.2), (-1.2, 0.5), (1.6, 1.0), (-0.1, -1.9)])
def test_the_fit_finds_the_pointing_error_and_the_signal_from_one_circle(phi):
    g = _lens()
    table = ResponseTable(g, 20.0)
    rng = np.random.default_rng(1)
    fit = fit_first_light(_circle_samples(phi, 40.0, g, 1.5, noise=0.05, rng=rng), table, 2,
                          2.0)
    assert fit is not None
    assert math.hypot(fit.phi_deg[0] - phi[0], fit.phi_deg[1] - phi[1]) < 0.25
    assert fit.x1 == pytest.approx(40.0, rel=0.1)


def test_a_flat_response_leaves_the_centre_of_what_it_allows():
    """A focused lens is flat inside: a small circle around a target near the axis reads the
    same everywhere, so the fit says 'near the axis' (the centre of the flat region)."""
    g = _lens(half_fov_deg=2.0, edge_deg=0.05)
    fit = fit_first_light(_circle_samples((0.1, 0.0), 10.0, g, 0.3), ResponseTable(g, 20.0), 2,
                          2.0)
    assert math.hypot(*fit.phi_deg) < 0.6 and fit.phi_std_deg > 0.3


@pytest.mark.parametrize("values", [[3.0], [2.0, 1.0], [0.1, 0.7, 0.2],
                                    [1e-300, 3.0, 7.5, 0.25], [1.0, math.nan, 2.0], []])
def test_the_fits_median_is_numpys_to_the_bit(values):
    rng = np.random.default_rng(len(values))
    for a in (np.array(values, dtype=float), rng.random(len(values)) * 10.0 ** rng.integers(
            -5, 5, len(values))):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            expected = float(np.median(a))
        got = _median(a)
        assert (math.isnan(got) and math.isnan(expected)) or got == expected


def test_the_first_fit_imports_nothing_in_its_control_period():
    """np.median imports numpy.ma on its first call (about 25 ms inside one control period);
    the fit does not."""
    code = ("import sys, math\n"
            "sys.path.insert(0, 'tests')\n"
            "from test_supervisor import _lens, _circle_samples\n"
            "from uwoc_mj.tracking.supervisor import ResponseTable, fit_first_light\n"
            "g = _lens(); table = ResponseTable(g, 20.0)\n"
            "before = set(sys.modules)\n"
            "fit = fit_first_light(_circle_samples((0.3, -0.2), 40.0, g, 1.5), table, 2, 2.0)\n"
            "assert fit is not None\n"
            "print(sorted(set(sys.modules) - before))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=str(Path(__file__).parents[1]))
    assert out.stdout.strip() == "[]"


def test_a_response_table_interpolates_as_numpy_to_the_bit(monkeypatch):
    """A response table's look-up (belief.c's numpy.interp with the index guessed from the
    table's even spacing) is np.interp's to the bit: between and at the nodes, a bit either
    side of each, below and beyond the table, nan and infinities; on a cliff and a smooth
    response; a scalar and a strided array take numpy's own, and so does every call where
    the compiled arithmetic is not built."""
    from uwoc_mj.tracking import belief_native, supervisor

    monkeypatch.setattr(supervisor, "_INTERP", [None])
    unbuilt = ResponseTable(_lens(), 20.0)
    x = np.linspace(-1.0, 25.0, 999)
    assert unbuilt(x).tobytes() == np.interp(x, unbuilt.theta, unbuilt.values,
                                             right=unbuilt.values[-1]).tobytes()
    monkeypatch.undo()

    assert supervisor._compiled_interp() is belief_native.functions()[22]
    rng = np.random.default_rng(11)
    for g, reach in ((_lens(), 20.0), (lambda t: math.exp(-0.5 * (t / 2.0) ** 2), 40.0)):
        table = ResponseTable(g, reach)
        x = np.concatenate([rng.uniform(-1.0, 1.2 * reach, 20000), table.theta,
                            np.nextafter(table.theta, -1.0), np.nextafter(table.theta, 1e9),
                            [np.nan, np.inf, -np.inf, -0.0, reach]])
        want = np.interp(x, table.theta, table.values, right=table.values[-1])
        assert table(x).tobytes() == want.tobytes()
        grid = x[:20000].reshape(100, 200)
        assert table(grid).tobytes() == want[:20000].reshape(100, 200).tobytes()
        assert table(grid.T).tobytes() == np.interp(grid.T, table.theta, table.values,
                                                    right=table.values[-1]).tobytes()
        assert table(np.float64(1.7)) == np.interp(1.7, table.theta, table.values)


def _scores_over_the_full_grid(samples, response, n_axes, axis, qpd_response, qpd_variance):
    """The fit's x1 and score per grid point made over (points, samples, axes) at once, the
    fit's former arrays: its per-axis angles must give these to the bit."""
    psi = np.array([s.psi_deg[:n_axes] for s in samples], dtype=float)
    g_rel = np.array([s.gimbal_deg[:n_axes] for s in samples], dtype=float)
    g_rel -= g_rel[-1]
    v = np.array([s.v_d for s in samples], dtype=float)
    var = np.array([max(s.variance, 1e-30) for s in samples], dtype=float) + (
        0.05 * np.max(v)) ** 2
    grids = np.meshgrid(*([axis] * n_axes), indexing="ij")
    phi = np.stack([g.ravel() for g in grids], axis=1)
    ang = phi[:, None, :] + (g_rel + psi)[None, :, :]
    g = response(np.sqrt(np.sum(ang * ang, axis=2)))
    w = 1.0 / var
    x1 = np.maximum(np.sum(w * v * g, axis=1) / np.maximum(np.sum(w * g * g, axis=1), 1e-300),
                    0.0)
    score = np.sum(w * (v[None, :] - x1[:, None] * g) ** 2, axis=1)
    for j, s in enumerate(samples):
        if qpd_response is None or s.qpd is None or s.v_d <= 0.0:
            continue
        for a in range(n_axes):
            q = qpd_response(np.abs(ang[:, j, a])) * np.sign(ang[:, j, a])
            score += (s.qpd[a] - q) ** 2 / qpd_variance
    return phi, x1, score


@pytest.mark.parametrize("n_axes", [1, 2])
@pytest.mark.parametrize("quadrant", [False, True])
@pytest.mark.parametrize("n_samples", [2, 5, 8])
def test_the_fits_per_axis_angles_give_the_full_grids_numbers_to_the_bit(n_axes, quadrant,
                                                                        n_samples,
                                                                        monkeypatch):
    """The fit makes its squares and quadrant differences per axis and spreads them onto the
    grid (the n^2 points take n values per axis), sums over fewer than 8 samples by columns
    and takes the chosen points from their indices: its x1, scores and result are those of
    the (points, samples, axes) arrays and numpy's sums over them bit for bit, on random
    circles, gimbal motion, dark samples and quadrant readings (2 samples: a quadrant
    detector's fit)."""
    from uwoc_mj.tracking import supervisor

    g = _lens()
    table = ResponseTable(g, 20.0)
    qpd = ResponseTable(lambda t: math.tanh(t / 0.5), 20.0) if quadrant else None
    rng = np.random.default_rng(7 + n_axes + 2 * quadrant)
    seen = []
    real_min = np.min

    def spy(score, *args, **kwargs):  # the scores the fit takes its best from
        seen.append(np.array(score))
        return real_min(score, *args, **kwargs)

    monkeypatch.setattr(supervisor.np, "min", spy)
    fitted = 0
    for _ in range(20):
        phi = tuple(rng.normal(0.0, 1.0, 2))
        samples = []
        for j, s in enumerate(_circle_samples(phi, 10.0, g, float(rng.uniform(0.3, 1.5)),
                                               n=n_samples, noise=0.05, rng=rng)):
            gimbal = tuple(rng.normal(0.0, 0.1, 2))
            q = tuple(np.tanh(np.add(phi, s.psi_deg) / 0.5)) if quadrant and j % 3 else None
            samples.append(FitSample(0.0 if j == 2 else s.v_d, s.psi_deg, gimbal, q,
                                     s.variance))
        seen.clear()
        fit = fit_first_light(samples, table, n_axes, 2.0, qpd, 1e-4,
                              0.05 if quadrant else None)
        if fit is None and not seen:  # every sample dark: no fit, nothing scored
            continue
        assert len(seen) == 1
        psi = np.array([s.psi_deg[:n_axes] for s in samples])
        g_rel = np.array([s.gimbal_deg[:n_axes] for s in samples])
        g_rel -= g_rel[-1]
        reach = 2.0 + float(np.max(np.abs(psi + g_rel)))
        step = max(2.0 / 12.0, reach / 80.0)
        if quadrant:
            step = max(min(step, 0.05), reach / 400.0)
        axis = np.arange(-reach, reach + 0.5 * step, step)
        points, x1, score = _scores_over_the_full_grid(samples, table, n_axes, axis, qpd, 1e-4)
        assert np.array_equal(seen[0], score)
        near = score <= float(real_min(score)) + supervisor.FIT_CHI2_BAND
        if fit is None:  # no aligned signal above zero where the scores are best
            assert not _median(x1[near]) > 0.0
            continue
        fitted += 1
        assert fit.x1 == _median(x1[near])
        centre = points[near].mean(axis=0)
        assert fit.phi_deg == tuple(float(c) for c in centre)
        spread = float(np.sqrt(np.mean(np.sum((points[near] - centre) ** 2, axis=1))
                               / n_axes))
        assert fit.phi_std_deg == max(spread, step)
    assert fitted >= 10


@pytest.mark.parametrize("samples", list(range(1, 13)))
def test_sums_over_samples_are_numpys_sums_along_rows_to_the_bit(samples):
    """The fit's sums over its samples of (samples, points) arrays (rows added onto 0.0 below
    8 samples, numpy's beyond) against ``np.sum(axis=1)`` of the (points, samples) layout,
    on values over 16 decades with signed zeros among them."""
    from uwoc_mj.tracking.supervisor import _sample_sums

    rng = np.random.default_rng(samples)
    values = rng.standard_normal((4000, samples)) * 10.0 ** rng.integers(-8, 8, (4000, samples))
    values[rng.random(values.shape) < 0.1] = -0.0
    values[rng.random(values.shape) < 0.02] = 0.0
    expected = np.sum(values, axis=1).view(np.int64)
    assert np.array_equal(_sample_sums(values.T).view(np.int64), expected)
    assert np.array_equal(_sample_sums(np.ascontiguousarray(values.T)).view(np.int64),
                          expected)


def test_no_light_is_no_fit_and_the_gimbals_motion_is_accounted_for():
    g = _lens()
    table = ResponseTable(g, 20.0)
    dark = [FitSample(0.0, (0.0, 0.0), (0.0, 0.0), None, 1e-6)] * 4
    assert fit_first_light(dark, table, 2, 2.0) is None
    # The gimbal turns 0.125 deg in pan a sample past a still target at bearing 0.375 deg:
    # the error at the last sample (0.875 - 0.375) is what the fit reports.
    samples = []
    for j, s in enumerate(_circle_samples((0.0, 0.0), 10.0, g, 1.5)):
        phi_j = 0.125 * j - 0.375
        v = 10.0 * g(math.hypot(phi_j + s.psi_deg[0], s.psi_deg[1]))
        samples.append(FitSample(v, s.psi_deg, (0.125 * j, 0.0), None, 1e-4))
    fit = fit_first_light(samples, table, 2, 2.0)
    assert fit.phi_deg[0] == pytest.approx(0.5, abs=0.15)
    assert fit.phi_deg[1] == pytest.approx(0.0, abs=0.15)


@pytest.mark.parametrize(("half_fov", "reach"), [(1.5, 12.0), (30.0, 150.0)])
def test_the_search_leaves_no_gap_wider_than_the_field_of_view(half_fov, reach):
    """Every direction within ``reach`` of the centre passes within a half field of view of a
    sample of the search's path before it returns to the centre for the last time (pitch 1.5,
    step 1 half field of view, as the loop builds it)."""
    s = SpiralSearch(n_axes=2, pitch_deg=1.5 * half_fov, speed_deg=half_fov,
                     slew_deg=10.0, max_radius_deg=170.0, rate_limit_deg=1e9,
                     first_radius_deg=2.5 * half_fov)
    s.start_at([0.0, 0.0], [0.0, 0.0])
    total = sum(s.cycle_periods[:-1]) + s.cycle_periods[-1]
    path = np.array([s.offset_deg(j) for j in range(total)])
    grid = np.stack(np.meshgrid(np.linspace(-reach, reach, 41),
                                np.linspace(-reach, reach, 41)), -1).reshape(-1, 2)
    grid = grid[np.hypot(grid[:, 0], grid[:, 1]) <= reach]
    nearest = np.min(np.hypot(grid[:, None, 0] - path[None, :, 0],
                              grid[:, None, 1] - path[None, :, 1]), axis=1)
    assert np.max(nearest) <= half_fov


def test_a_lens_receiver_started_far_outside_its_field_of_view_acquires_and_holds():
    """A defocused lens (half field of view 2.9 deg) pointed 15 deg away from a still
    transmitter: nothing in view at first; the search finds it, the fit hands over, and it
    holds."""
    s = scenario(duration_s=20.0, water={"current_m_s": [0.0, 0.0, 0.0]},
                 transmitter={"beam": "gaussian", "divergence_deg": 5.0,
                              "drift": {"kind": "none"}},
                 receiver={"optics": "lens", "spot_diameter_m": 0.0016, "axes": ["pan", "tilt"],
                           "initial_pan_deg": 12.0, "initial_tilt_deg": -9.0},
                 channel={"model": "physical"}, estimator={"kind": "circular_scan"})
    r = uwoc_mj.simulate(s)
    tr, m = r.trace, r.metrics
    t = tr["t_s"]
    assert tr["in_view"][0] == 0 and np.any(tr["lock_state"][t < 1.5] == 2)  # searching
    assert m["time_to_lock_s"] is not None and m["time_to_lock_s"] < 10.0
    after = t > m["time_to_lock_s"] + 2.0
    assert np.all(tr["in_view"][after] == 1)
    assert np.degrees(np.max(np.hypot(tr["phi_rad"][after], tr["tilt_rad"][after]))) < 1.0


def test_a_bare_photodiode_facing_away_turns_round_and_finds_the_transmitter():
    """The paper's receiver started 110 deg off (the LED behind its 30 deg half field of
    view): the sweep on one axis (turning points +45, -90, +135, ... deg) finds it on its
    second leg. (From 120 deg off the LED sits on that leg's edge, -90 - 30 deg, and is seen
    on the fourth, after 11.3 s.)"""
    s = scenario(duration_s=20.0, water={"current_m_s": [0.0, 0.0, 0.0]},
                 transmitter={"drift": {"kind": "none"}},
                 receiver={"initial_pan_deg": 110.0},
                 estimator={"kind": "target_motion"})
    r = uwoc_mj.simulate(s)
    m = r.metrics
    assert m["time_to_lock_s"] is not None and m["time_to_lock_s"] < 10.0
    assert abs(np.degrees(r.trace["phi_rad"][-1])) < 3.0


def _sabotaged_quadrant(drift: dict):
    """The quadrant link (12 s, the transmitter's ``drift``) whose tracker's pan estimate is
    thrown 8 deg off at its 40th step (t = 4 s): the run."""
    from uwoc_mj.api.library import load_scenario
    from uwoc_mj.sim.loop import ClosedLoop
    from uwoc_mj.sim.world import World

    s = load_scenario("quadrant").with_(
        {"duration_s": 12.0, **{f"transmitter.drift.{k}": v for k, v in drift.items()}})
    builtin = ClosedLoop(World(s), np.random.default_rng(0)).receiver.tracker
    ticks = []

    class Saboteur:
        def __getattr__(self, name):
            return getattr(builtin, name)

        def step(self, reading, u_applied):
            ticks.append(1)
            x = builtin.step(reading, u_applied)
            if len(ticks) == 40:
                builtin.z[builtin.i_phi[0]] += 8.0
                x = builtin.x
            return x

    return uwoc_mj.simulate(s, estimator_object=Saboteur())


def test_a_diverged_estimate_is_caught_and_the_link_is_fitted_again():
    """A tracker whose estimate is thrown 8 deg off while the quadrant detector still sees
    the (still) transmitter: the supervisor sees the estimate outside the field of view that
    sees the light, stops the gimbal, fits again and tracks; the gimbal never runs away."""
    r = _sabotaged_quadrant({"kind": "none"})
    m = r.metrics
    assert m["divergences"] >= 1 and m["lock_losses"] >= 1
    phi = np.degrees(np.hypot(r.trace["phi_rad"], r.trace["tilt_rad"]))
    assert np.max(phi) < 9.0  # stopped before it turned much beyond the 8 deg it was thrown
    assert np.max(phi[r.trace["t_s"] > 9.0]) < 0.5  # and tracks again (to the backlash)


def test_a_diverged_estimate_on_a_swaying_link_is_recovered_by_the_quadrants_sign():
    """The same on the shipped swaying link: while the gimbal holds, the spot leaves the
    quadrant's linear range; the step towards the saturated difference's sign brings it
    back, and the first difference in range re-centres the filter
    (tracking/quadrant_recovery.py), before a divergence is counted: in view throughout."""
    r = _sabotaged_quadrant({})
    assert r.metrics["in_view_fraction"] == 1.0 and r.metrics["lock_losses"] == 0
    phi = np.degrees(np.hypot(r.trace["phi_rad"], r.trace["tilt_rad"]))
    assert np.max(phi[r.trace["t_s"] > 9.0]) < 1.5


def test_each_tick_hands_its_decision_to_command_and_nothing_is_kept_between():
    """The supervisor's per-tick state is the Tick it returns: command() acts on the tick it
    is given, whatever the supervisor ticked last."""
    from test_contracts import Still

    from uwoc_mj.tracking.control import StateFeedback
    from uwoc_mj.tracking.readings import Reading
    from uwoc_mj.tracking.supervisor import CONTROL, HOLD, TRACK, Supervisor, Tick

    lqr = StateFeedback((0.5, 1.0))
    supervisor = Supervisor(Still(), [lqr], None, n_axes=1, half_fov_deg=30.0,
                            response=lambda t: math.cos(math.radians(t)), rate_limit_deg=27.5,
                            search_after_periods=20, fit_periods=1, fit_at_start=False)
    tick = supervisor.tick(Reading(v_d=1.0), True, [0.0], (0.0, 0.0), (0.0, 0.0), 1e-3)
    assert isinstance(tick, Tick) and tick.drive == CONTROL and supervisor.state == TRACK
    x_hat = np.array([1.0, 2.0, 0.5])
    assert supervisor.command(Tick(x_hat, CONTROL), [0.0]) == [-(0.5 * 2.0 + 1.0 * 0.5)]
    # A hold stops the gimbal: u cancels the rate in force, whatever ticked last.
    assert supervisor.command(Tick(x_hat, HOLD), [0.3]) == pytest.approx([-0.3])


def test_a_response_table_resolves_its_compiled_look_up_once_not_per_call(monkeypatch):
    """The table asks for belief.c's look-up when it is built; its calls (the fit's, a
    period's) use what it got, and give np.interp's numbers."""
    from uwoc_mj.tracking import supervisor

    table = ResponseTable(_lens(), 20.0)
    asked = []
    monkeypatch.setattr(supervisor, "_compiled_interp", lambda: asked.append(1))
    x = np.linspace(-1.0, 25.0, 99)
    for _ in range(3):
        assert table(x).tobytes() == np.interp(x, table.theta, table.values,
                                               right=table.values[-1]).tobytes()
    assert asked == []


def test_the_quadrant_linear_range_is_one_level_for_the_supervisor_and_the_check(monkeypatch):
    """quadrant_recovery.SATURATION_LEVEL is the level the supervisor's linear range and the
    design check's figure read: on q = tanh(theta / 0.5 deg) the range's edge is at 0.5
    atanh(level) (1.1488 deg at 0.98, 0.2747 deg at 0.5) to the table's step (its first node
    at the level), and the check's root finding to 1e-9."""
    from uwoc_mj.design import check
    from uwoc_mj.tracking import quadrant_recovery, supervisor
    from uwoc_mj.tracking.control import StateFeedback
    from uwoc_mj.tracking.supervisor import Supervisor

    def qpd(e_rad):
        return math.tanh(math.degrees(e_rad) / 0.5)

    def edge(level):
        monkeypatch.setattr(supervisor, "SATURATION_LEVEL", level)
        monkeypatch.setattr(check, "SATURATION_LEVEL", level)
        s = Supervisor(None, [StateFeedback((0.5, 1.0))], None, n_axes=1, half_fov_deg=2.0,
                       response=lambda t: 1.0, rate_limit_deg=27.5, search_after_periods=20,
                       fit_periods=1, fit_at_start=False, qpd_response=qpd)
        step = float(s.qpd_table.theta[1])
        return s.linear_range.edge_deg, step, check.qpd_linear_deg(qpd, 2.0)

    assert supervisor.SATURATION_LEVEL is check.SATURATION_LEVEL is (
        quadrant_recovery.SATURATION_LEVEL)
    for level in (quadrant_recovery.SATURATION_LEVEL, 0.5):
        want = 0.5 * math.atanh(level)
        table_edge, step, check_edge = edge(level)
        assert want <= table_edge < want + step
        assert check_edge == pytest.approx(want, rel=1e-9)


class _StuckTracker:
    """A one-axis tracker whose estimate stays where it is put, whatever the samples say
    (as a filter whose update carries nothing does): x = [x1, phi, phidot, omega]."""

    def __init__(self, phi_deg):
        self.x = np.array([10.0, phi_deg, 0.0, 0.0])

    def step(self, reading, u_prev):
        return self.x.copy()

    def coast(self, u_prev, rate=None):
        return self.x.copy()

    def axis_view(self, x, axis=0):
        return x

    def scan_deg(self, k):
        return 0.0, 0.0

    def reset(self):
        pass

    def start_from(self, x1, phi_deg, phi_std_deg):
        self.x = np.array([x1, phi_deg[0], 0.0, 0.0])


class _Follow:
    """A controller that turns the gimbal onto the estimate in one period."""

    def command(self, view):
        return -float(view[1])

    def reset(self):
        pass


def test_an_estimate_outside_the_lit_field_of_view_holds_the_gimbal_until_it_is_refitted():
    """The estimate put 8 deg off (half field of view 2.9 deg) while every sample has light:
    the supervisor never hands it to the controllers (which would turn the light off the
    detector in one period); after ``lost_periods`` lit samples it counts a divergence and
    fits again from the samples, and the fitted estimate drives the gimbal."""
    from uwoc_mj.tracking.readings import Reading
    from uwoc_mj.tracking.supervisor import FIT, TRACK, Supervisor

    sup = Supervisor(_StuckTracker(8.0), [_Follow()], None, n_axes=1, half_fov_deg=2.9,
                     response=_lens(2.9, 0.3), rate_limit_deg=27.5, search_after_periods=20,
                     fit_periods=2, fit_at_start=False, lost_periods=5)
    lit = Reading(v_d=10.0)
    commands, states = [], []
    for _ in range(5):
        x = sup.tick(lit, True, [0.0], [0.0], [0.0], 1e-4)
        commands.append(sup.command(x, [0.0])[0])
        states.append(sup.state)
    assert commands == [0.0] * 5  # held from the first suspect sample, never u = -8
    assert states == [TRACK] * 4 + [FIT] and sup.divergences == 1
    for _ in range(2):  # the fit's cycle, the gimbal still
        x = sup.tick(lit, True, [0.0], [0.0], [0.0], 1e-4)
    assert sup.state == TRACK and abs(x.x_hat[1]) < 1.0  # inside the lit view again
    assert sup.command(x, [0.0])[0] == pytest.approx(-x.x_hat[1])


def test_an_estimate_briefly_outside_the_field_of_view_resumes_control_when_it_returns():
    """One suspect sample then an estimate back inside the view: held once, no loss, the
    controllers drive again."""
    from uwoc_mj.tracking.readings import Reading
    from uwoc_mj.tracking.supervisor import Supervisor

    tracker = _StuckTracker(5.0)
    sup = Supervisor(tracker, [_Follow()], None, n_axes=1, half_fov_deg=2.9,
                     response=_lens(2.9, 0.3), rate_limit_deg=27.5, search_after_periods=20,
                     fit_periods=2, fit_at_start=False, lost_periods=5)
    lit = Reading(v_d=10.0)
    x = sup.tick(lit, True, [0.0], [0.0], [0.0], 1e-4)
    assert sup.command(x, [0.0]) == [0.0]
    tracker.x[1] = 0.5
    x = sup.tick(lit, True, [0.0], [0.0], [0.0], 1e-4)
    assert sup.command(x, [0.0]) == [-0.5] and sup.losses == 0


class _DarkTaker(_StuckTracker):
    """A :class:`_StuckTracker` whose response covers the field of view's edge, counting the
    dark samples it is given."""

    uses_dark_samples = True

    def __init__(self):
        super().__init__(0.0)
        self.dark_steps = 0

    def step(self, reading, u_prev):
        self.dark_steps += bool(reading.dark)
        return self.x.copy()


@pytest.mark.parametrize("fit_periods", [1, 4, 20])
def test_a_dark_sample_goes_to_the_tracker_only_within_a_scan_cycle_of_a_lit_one(fit_periods):
    """A tracker that takes dark samples is given each dark one among the lit ones of the same
    scan cycle (the last ``fit_periods`` tracking periods, this one included), and a clipped
    one never; after a cycle without light it coasts. Lit, then 30 dark, then lit and 3 dark
    of which the second clipped."""
    from uwoc_mj.tracking.readings import Reading
    from uwoc_mj.tracking.supervisor import Supervisor

    tracker = _DarkTaker()
    sup = Supervisor(tracker, [_Follow()], None, n_axes=1, half_fov_deg=2.9,
                     response=_lens(2.9, 0.3), rate_limit_deg=27.5, search_after_periods=100,
                     fit_periods=fit_periods, fit_at_start=False)
    lit, dark = Reading(v_d=10.0), Reading(v_d=0.0)
    sup.tick(lit, True, [0.0], [0.0], [0.0], 1e-4)
    for _ in range(30):
        sup.tick(dark, False, [0.0], [0.0], [0.0], 1e-4)
    assert tracker.dark_steps == fit_periods - 1
    sup.tick(lit, True, [0.0], [0.0], [0.0], 1e-4)
    for saturated in (False, True, False):
        sup.tick(dark, False, [0.0], [0.0], [0.0], 1e-4, saturated)
    # The three dark periods are 1, 2 and 3 after the lit one.
    taken = sum(1 for j, saturated in ((1, False), (2, True), (3, False))
                if j < fit_periods and not saturated)
    assert tracker.dark_steps == fit_periods - 1 + taken


@pytest.mark.parametrize("n_axes", [1, 2])
def test_the_periods_to_cover_a_radius_are_when_the_pattern_first_reaches_it(n_axes):
    """periods_to_cover(r): within the first cycle, the pattern has been r from its centre
    by then; the spiral first then (r = sqrt(2 s b) in arc length s), the sweep at its
    turning point past r (legs p, 3p, 5p, ...: K^2 p along the path); beyond the first
    cycle, the whole of it and a part of the second."""
    search = SpiralSearch(n_axes=n_axes, pitch_deg=2.0, speed_deg=0.5, slew_deg=2.0,
                          max_radius_deg=40.0, first_radius_deg=5.0)
    search.start_at([0.0] * n_axes, [0.0] * n_axes)
    for r in (1.0, 3.0, 4.9):
        j = search.periods_to_cover(r)
        assert max(search.covered_radius_deg(i) for i in range(j + 1)) >= r - 1e-9
        if n_axes == 2:
            assert max(search.covered_radius_deg(i) for i in range(j - 1)) < r
    first = search.cycle_periods[0]
    assert first < search.periods_to_cover(8.0) < first + search.cycle_periods[1]


def _bare_started_outside(kind: str, pan_deg: float):
    """The paper's bare photodiode (30 deg half field of view) on one axis started ``pan_deg``
    off a still transmitter (99 deg: 3.3 half fields of view, as the zoo's tuning case 72),
    8 s."""
    s = scenario(duration_s=8.0, water={"current_m_s": [0.0, 0.0, 0.0]},
                 transmitter={"drift": {"kind": "none"}},
                 receiver={"initial_pan_deg": pan_deg}, estimator={"kind": kind})
    return uwoc_mj.simulate(s)


@pytest.mark.parametrize("pan_deg", [99.0, -99.0])
def test_the_belief_trackers_search_sweeps_a_wide_view_at_the_gimbals_rate_limit(pan_deg):
    """Started outside a wide field of view, the time to first light is the search's. At a
    quarter of the gimbal's rate limit (6.9 deg a period, the other trackers' sweep) the
    transmitter 99 deg off on the sweep's second side was in view only after 5.8 s, on its
    first side after 3.0 s. The belief tracker's sweep runs at the pattern's top speed (a
    half field of view a period, at most the 27.5 deg rate limit): the commanded rate while
    searching reaches the limit, the transmitter is in view within 3.5 s on either side, and
    held from there."""
    limit_deg = 27.5  # 4.8 rad/s over the 0.1 s control period
    tr = _bare_started_outside("belief", pan_deg).trace
    t = tr["t_s"]
    searching = tr["lock_state"] == 2
    rate_deg = np.degrees(np.abs(tr["gimbal_rate_cmd_rad_s"])) * 0.1
    assert tr["in_view"][0] == 0 and searching.any()
    assert np.max(rate_deg[searching]) >= 0.95 * limit_deg
    seen = tr["pointing_loss_db"] < 10.0
    first = int(np.argmax(seen))
    assert seen.any() and t[first] < 3.5
    assert np.mean(seen[first:]) >= 0.85
    assert abs(np.degrees(tr["phi_rad"][-1])) < 10.0


def test_the_other_trackers_searches_keep_a_quarter_of_the_rate_limit():
    """target_motion's sweep from the same start: its commanded rate stays within a quarter
    of the rate limit (its runs, and the shipped scenarios', are what they were)."""
    tr = _bare_started_outside("target_motion", -99.0).trace
    searching = tr["lock_state"] == 2
    assert searching.any()
    rate_deg = np.degrees(np.abs(tr["gimbal_rate_cmd_rad_s"][searching])) * 0.1
    assert np.max(rate_deg) <= 0.25 * 27.5 + 0.2


def test_a_search_runs_at_the_speed_it_is_started_with_up_to_its_top_speed():
    """start_at(speed_deg=...): the pattern's path at that speed (the same offsets reached in
    a quarter of the periods at four times the speed), the speed above top_speed_deg
    refused, and without it the constructor's speed."""
    slow = SpiralSearch(n_axes=1, pitch_deg=45.0, speed_deg=5.0, slew_deg=5.0,
                        max_radius_deg=170.0, rate_limit_deg=27.5, top_speed_deg=20.0)
    fast = SpiralSearch(n_axes=1, pitch_deg=45.0, speed_deg=5.0, slew_deg=5.0,
                        max_radius_deg=170.0, rate_limit_deg=27.5, top_speed_deg=20.0)
    slow.start_at([0.0], [0.0], revisit=False)
    fast.start_at([0.0], [0.0], revisit=False, speed_deg=20.0)
    for j in range(12):
        assert fast.offset_deg(j)[0] == pytest.approx(slow.offset_deg(4 * j)[0], abs=1e-9)
    assert fast.rate_command(0)[0] == pytest.approx(20.0)
    # 40 deg is covered at the sweep's first turning point, 45 deg along the path.
    assert fast.periods_to_cover(40.0) == 3 and slow.periods_to_cover(40.0) == 9
    with pytest.raises(ValueError, match="speed_deg"):
        fast.start_at([0.0], [0.0], speed_deg=21.0)
    with pytest.raises(ValueError, match="top_speed_deg"):
        SpiralSearch(n_axes=1, speed_deg=5.0, top_speed_deg=4.0)


def test_the_supervisors_first_search_command_sends_the_patterns_first_period():
    """After ``search_after_periods`` dark periods the search starts; the rate its first
    command sets (eq. 6: over the period after the coming one) is the pattern's period 0,
    and each later one the next period's, so the gimbal runs the planned path."""
    from uwoc_mj.tracking.readings import Reading
    from uwoc_mj.tracking.supervisor import SEARCH, Supervisor

    search = SpiralSearch(n_axes=1, pitch_deg=4.0, speed_deg=1.0, slew_deg=1.0,
                          max_radius_deg=40.0)
    class Rest(_Follow):  # the coast does not move the gimbal
        def command(self, view):
            return 0.0

    sup = Supervisor(_StuckTracker(-2.5), [Rest()], search, n_axes=1, half_fov_deg=2.9,
                     response=_lens(2.9, 0.3), rate_limit_deg=27.5, search_after_periods=3,
                     fit_periods=2, fit_at_start=False)
    lit, dark = Reading(v_d=10.0), Reading(v_d=0.0)
    sup.tick(lit, True, [0.0], [0.0], [0.0], 1e-4)
    sup.tick(lit, True, [0.0], [0.0], [0.0], 1e-4)  # seen at 0 deg, estimated 2.5 deg off
    rate_now, pointing, sent = 0.0, 0.0, []
    for _ in range(12):
        tick = sup.tick(dark, False, [0.0], [rate_now], [pointing], 1e-4)
        u = sup.command(tick, [rate_now])[0]
        pointing += rate_now
        rate_now += u
        if sup.state == SEARCH:
            sent.append(rate_now)
    assert search.slew_periods == 3 and search.centre[0] == pytest.approx(2.5)
    np.testing.assert_allclose(sent, [search.rate_command(j)[0] for j in range(len(sent))])
    assert sent[:3] == pytest.approx([2.5 / 3] * 3)  # the slew: all of it, from period 0


def _arrays_iterated(run) -> list[str]:
    """The comprehensions inside ``run()`` that loop over an ndarray: each such loop ends in an
    IndexError numpy formats and Python clears (the array's iterator is the sequence protocol's),
    a string made and dropped at every call. Seen by ``sys.settrace``: a comprehension's
    argument ``.0`` is the iterator it loops over."""
    seen = []

    def trace(frame, event, arg):
        if event == "call" and frame.f_code.co_name in ("<genexpr>", "<listcomp>"):
            it = frame.f_locals.get(".0")
            reduced = it.__reduce__() if type(it).__name__ == "iterator" else None
            if reduced and reduced[1] and isinstance(reduced[1][0], np.ndarray):
                seen.append(f"{frame.f_code.co_filename}:{frame.f_lineno}")
        return None

    sys.settrace(trace)
    try:
        run()
    finally:
        sys.settrace(None)
    return seen


def test_the_fit_and_the_search_loop_over_no_array():
    """The first-light fit's result and each search period's commands come out as floats
    without a loop over an ndarray (``_arrays_iterated``), at the same values."""
    from uwoc_mj.tracking.readings import Reading
    from uwoc_mj.tracking.supervisor import SEARCH, Supervisor

    g = _lens()
    samples = _circle_samples((0.3, -0.2), 40.0, g, 1.5, noise=0.05,
                              rng=np.random.default_rng(1))
    table, fits = ResponseTable(g, 20.0), []  # the table is built once, outside the ticks
    assert _arrays_iterated(lambda: fits.append(fit_first_light(samples, table, 2, 2.0))) == []
    assert all(type(c) is float for c in fits[0].phi_deg)

    search = SpiralSearch(n_axes=1, pitch_deg=4.0, speed_deg=1.0, slew_deg=1.0,
                          max_radius_deg=40.0)
    sup = Supervisor(_StuckTracker(-2.5), [_Follow()], search, n_axes=1, half_fov_deg=2.9,
                     response=_lens(2.9, 0.3), rate_limit_deg=27.5, search_after_periods=3,
                     fit_periods=2, fit_at_start=False)
    lit, dark = Reading(v_d=10.0), Reading(v_d=0.0)
    sup.tick(lit, True, [0.0], [0.0], [0.0], 1e-4)
    sup.tick(lit, True, [0.0], [0.0], [0.0], 1e-4)
    sent = []

    def periods():
        for _ in range(8):
            tick = sup.tick(dark, False, [0.0], [0.25], [0.0], 1e-4)
            if sup.state == SEARCH:
                sent.append((sup.command(tick, [0.25]), sup._search_j - 1))

    assert _arrays_iterated(periods) == []
    assert sent and all(type(u[0]) is float for u, _ in sent)
    assert [u[0] for u, _ in sent] == [float(search.u_command(j, [0.25])[0]) for _, j in sent]


@pytest.mark.parametrize("period_s,periods", [(0.1, 5), (0.2, 2), (0.05, 10), (0.3, 1),
                                              (1.0, 1)])
def test_the_coasts_follow_of_the_prediction_is_a_time_not_a_count_of_periods(period_s,
                                                                             periods):
    """Light lost while tracking: the controllers follow the tracker's prediction for
    ``COAST_FOLLOW_S`` (0.5 s: 5 periods at the zoo's 0.1 s, as before, 2 at 5 Hz, 10 at
    20 Hz, at least one), then the gimbal holds until the search starts; the run's
    supervisor is given the periods of its own control period (sim/pointing.py)."""
    from uwoc_mj.tracking.readings import Reading
    from uwoc_mj.tracking.supervisor import (
        COAST,
        COAST_FOLLOW_PERIODS,
        COAST_FOLLOW_S,
        CONTROL,
        HOLD,
        Supervisor,
        coast_follow_periods,
    )

    assert coast_follow_periods(period_s) == periods
    assert coast_follow_periods(0.1) == COAST_FOLLOW_PERIODS == 5
    assert periods == 1 or periods * period_s <= COAST_FOLLOW_S + 1e-12 < (
        periods + 1) * period_s
    sup = Supervisor(_StuckTracker(0.5), [_Follow()], None, n_axes=1, half_fov_deg=2.9,
                     response=_lens(2.9, 0.3), rate_limit_deg=27.5, search_after_periods=50,
                     fit_periods=2, fit_at_start=False, coast_follow=periods)
    sup.tick(Reading(v_d=10.0), True, [0.0], [0.0], [0.0], 1e-4)  # tracking, lit
    dark = Reading(v_d=0.0)
    drives = []
    for _ in range(periods + 3):
        tick = sup.tick(dark, False, [0.0], [0.0], [0.0], 1e-4)
        assert sup.state == COAST
        drives.append((tick.drive, sup.command(tick, [0.0])[0]))
    assert drives[:periods] == [(CONTROL, -0.5)] * periods  # the prediction followed
    assert [d for d, _ in drives[periods:]] == [HOLD] * 3  # then held


def test_a_5_hz_belief_whose_beam_is_swept_off_by_a_sway_stays_pointed():
    """fresh19's s09 (benchmarks/unseen: a defocused lens at 15 m, the 2 deg beam swept off
    the receiver by a 0.6 m sway, controller.period_s 0.2) with the belief: with five dark
    periods followed (1 s) the gimbal ran 3.4 deg on a first-light rate read wrong, and the
    search and the park after it left it off the lens's view, pointed (pointing loss under
    the zoo's 10 dB) 0.333 of the run where the still gimbal is 1.000; following 0.5 s (two
    periods) it is pointed 0.813 (measured 25 Dec 2026, docs/zoo.md)."""
    path = Path(__file__).resolve().parents[1] / "benchmarks" / "unseen" / \
        "fresh19_s09_slow_5hz_lens_green_laser.toml"
    result = uwoc_mj.simulate(str(path), overrides={"estimator.kind": "belief"})
    assert result.scenario.controller.period_s == 0.2
    pointed = np.mean(np.asarray(result.trace["pointing_loss_db"]) < 10.0)
    assert pointed >= 0.75
