"""A tenth new user's round (scenarios of their own, then misuse): what it found wrong.

A transmitter carried off by a current (0.08 m/s across a 6 m link, target_motion) left the
receiver's gimbal searching in circles for minutes. ``phi`` in the trace is wrapped to
+-180 deg but ``phi_hat`` is not (the search turns it by whole turns), and metrics.json took
both differences raw: 600 s gave ``estimation_rmse_phi_deg`` 4502 deg (5000 s: 44511) and
``rmse_phi_rate_deg_s`` 479 deg/s for a gimbal turning at 69 deg/s (each wrap of phi read as
a jump of 360 deg in one period). The phase portrait and the Rerun recording drew the same
jumps."""

from __future__ import annotations

import math

import numpy as np
from helpers import run

from uwoc_mj.outputs import metrics
from uwoc_mj.outputs.metrics import angle_difference_deg
from uwoc_mj.sim.trace import COLUMN


def test_an_angle_difference_is_taken_the_short_way_round():
    a = np.array([179.0, -179.0, 0.25, 725.0, -540.0, 180.0, 0.1234567])
    b = np.array([-179.0, 179.0, -0.5, 0.0, 0.0, -180.0, -0.7654321])
    got = angle_difference_deg(a, b)
    want = np.array([-2.0, 2.0, 0.75, 5.0, -180.0, 0.0, 0.1234567 + 0.7654321])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    assert np.all((got >= -180.0) & (got < 180.0))
    # exactly a - b, to the bit, wherever that is already within +-180 deg
    near = np.abs(a - b) <= 180.0
    assert np.array_equal(got[near], (a - b)[near])


def _wrapped_run():
    """A short run whose trace is then given a gimbal turning whole turns at 60 deg/s, the
    estimate unwrapped and 1 deg behind the truth (as a search in circles leaves them)."""
    _, r = run(duration_s=3.0)
    trace = r.trace
    n = trace.rows
    period = r.scenario.controller.period_s
    unwrapped = np.radians(60.0) * period * np.arange(n) * 3.0  # 180 deg/s: wraps every 2 s
    truth = np.angle(np.exp(1j * unwrapped))                     # wrapped to (-pi, pi]
    trace.data[:n, COLUMN["phi_rad"]] = truth
    trace.data[:n, COLUMN["phi_hat_rad"]] = unwrapped - np.radians(1.0)
    return r, trace, np.degrees(unwrapped)


def test_metrics_of_a_gimbal_turning_whole_turns_are_the_short_way_round():
    r, trace, unwrapped_deg = _wrapped_run()
    assert np.ptp(np.degrees(trace.column("phi_rad"))) > 300.0  # it did wrap
    m = metrics.compute(trace, r.scenario, 1.0, 3.0)
    # the estimate is 1 deg behind everywhere; before, whole turns counted (hundreds of deg)
    assert math.isclose(m["estimation_rmse_phi_deg"], 1.0, rel_tol=1e-9)
    # the true rate is 180 deg/s at every step; before, each wrap read as -3600 deg/s more
    assert math.isclose(m["rmse_phi_rate_deg_s"], 180.0, rel_tol=1e-9)


def test_a_run_that_never_wraps_keeps_its_metrics_to_the_bit():
    """The short way round changes nothing where there is no wrap (every shipped scenario)."""
    _, r = run(duration_s=3.0)
    trace = r.trace
    m = metrics.compute(trace, r.scenario, 1.0, 3.0)
    phi = np.degrees(trace.column("phi_rad"))
    phi_hat = np.degrees(trace.column("phi_hat_rad"))
    assert m["estimation_rmse_phi_deg"] == float(np.sqrt(np.mean(np.square(phi_hat - phi))))
    rate = np.diff(phi) / r.scenario.controller.period_s
    assert m["rmse_phi_rate_deg_s"] == float(np.sqrt(np.mean(np.square(rate))))

