"""benchmarks/dark_bound.py: the idealised receivers in the dark, on hand cases whose in view
is counted by hand (docs/history/zoo.md, "What a receiver can do in the dark")."""

import math

import numpy as np
import pytest


@pytest.fixture(scope="module")
def tool(load_benchmark):
    return load_benchmark("dark_bound")


def _cone(edge_deg):
    """log light of a cone beam along -x from the LED: 0 inside ``edge_deg``, -inf outside
    (the path left out: a constant margin then)."""
    axis = np.array([-1.0, 0.0, 0.0])

    def log_light(pos, rx_row):
        rel = rx_row[None] - pos
        cos_t = np.sum(rel / np.linalg.norm(rel, axis=1)[:, None] * axis, axis=1)
        inside = np.degrees(np.arccos(np.clip(cos_t, -1, 1))) < edge_deg
        return np.where(inside, 0.0, -np.inf)
    return log_light


def _run(tool, y, lit, sigma, tau=1e9):
    n = len(y)
    t = np.arange(n) * 0.1
    led = np.stack([np.full(n, 5.0), y, np.full(n, 2.0)], axis=1)
    rx = np.tile([0.0, 0.0, 2.0], (n, 1))
    ar, noise = tool.ou_walk(tau, np.full(3, sigma), 0.1)
    return tool.bound(t, led, rx, lit, np.zeros(n), _cone(2.0), 1.0, ar, noise, seed=1,
                      n_particles=300, n_candidates=50)


def test_still_transmitter_dark_for_a_known_time_is_held_by_all(tool):
    # Lit for 1 s, dark for 2 s (the beam off: a still LED whose light went), lit again: the
    # truth never moves, so every receiver that stays where it last saw it is in view.
    n = 40
    lit = np.ones(n, bool)
    lit[10:30] = False
    seen = _run(tool, np.zeros(n), lit, sigma=0.0)
    for policy in tool.POLICIES:
        assert seen[policy].all(), policy


def test_constant_walk_past_the_cone_hold_loses_it_after_the_counted_periods(tool):
    # The LED crosses y at 0.05 m/s 5 m away; dark from the period its bearing passes the
    # 2 deg cone. Held at the last lit bearing, the receiver (1 deg in-view radius) keeps it
    # while atan(y / 5) - atan(y0 / 5) < 1 deg: counted here in closed form. A walk known
    # exactly (no noise, no decay) is predicted exactly: coast and bayes keep it throughout.
    n = 200
    y = 0.005 * np.arange(n)
    bearing = np.degrees(np.arctan2(y, 5.0))
    lit = bearing < 2.0
    k0 = int(np.flatnonzero(lit)[-1])
    expected = int(np.sum(bearing[k0 + 1:] - bearing[k0] < 1.0))
    assert 0 < expected < n - k0 - 1
    seen = _run(tool, y, lit, sigma=0.0)
    assert int(np.sum(seen["hold"][k0 + 1:])) == expected
    assert seen["hold"][lit].all()
    assert seen["coast"].all() and seen["bayes"].all()


def test_the_dark_moves_the_posterior_off_the_cone(tool):
    # The LED sits still just inside the 2 deg cone's edge, then is 1.5 deg past the edge
    # (3.5 deg) for the rest: last seen still, held or coasted (zero velocity) the receiver
    # stays on the edge, out of view; the walk's posterior, told it is dark, leaves the cone
    # and finds the LED in some periods.
    n = 120
    y = np.full(n, 5.0 * math.tan(math.radians(1.9)))
    y[20:] = 5.0 * math.tan(math.radians(3.5))
    lit = np.degrees(np.arctan2(y, 5.0)) < 2.0
    seen = _run(tool, y, lit, sigma=0.2, tau=3.0)
    dark = ~lit
    assert dark.sum() == n - 20
    assert not seen["hold"][dark].any() and not seen["coast"][dark].any()
    assert seen["bayes"][dark].any()


def test_view_radius_of_a_cosine_response_is_the_10_db_angle(tool):
    class Cosine:
        def respond(self, vx, vy, vz):
            class R:
                fraction = vz
            return R()
    assert tool.view_radius_deg(Cosine()) == pytest.approx(math.degrees(math.acos(0.1)),
                                                          abs=1e-9)


def test_the_walks_model_fitted_to_an_ar2_velocity_is_its_own(tool):
    # A velocity drawn from a known AR(2) (an OU force through a first-order lag): the fit
    # gives its coefficients back; an axis that never moves keeps its velocity, noiseless.
    rng = np.random.default_rng(4)
    a1, a2, e = 1.9, -0.905, 0.01
    v = np.zeros((20000, 3))
    for k in range(2, len(v)):
        v[k, 0] = a1 * v[k - 1, 0] + a2 * v[k - 2, 0] + e * rng.standard_normal()
    v[:, 1] = 0.5 * v[:, 0]
    ar, noise = tool.fit_walk(v)
    assert ar[0] == pytest.approx([a1, a2], abs=0.01)
    assert noise[0] == pytest.approx(e, rel=0.03)
    assert ar[1] == pytest.approx(ar[0]) and noise[1] == pytest.approx(0.5 * noise[0])
    assert list(ar[2]) == [1.0, 0.0] and noise[2] == 0.0
