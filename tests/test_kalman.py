"""tracking/kalman.py computes filterpy's EKF bit for bit: checked against filterpy itself."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uwoc_mj.scenario import from_dict
from uwoc_mj.sim.loop import ClosedLoop
from uwoc_mj.sim.world import World
from uwoc_mj.tracking import paper_ekf
from uwoc_mj.tracking.kalman import ExtendedKalman, make_filter
from uwoc_mj.tracking.paper_ekf import SCAN_SEQUENCE_DEG, EKFSettings, PaperEKF
from uwoc_mj.tracking.two_axis_ekf import TwoAxisEKF, TwoAxisEKFSettings, two_axis_scan

SETTINGS = EKFSettings(x0=(5.0, 0.0, 0.0), p0_diag=(1.0, 100.0, 0.01),
                       q_diag=(1e-4, 1e-3, 1e-4), r_diag=(1e-3, 1e-3))


def two_axis_settings():
    """SETTINGS on both axes: each axis's angle and rate take the one axis's values."""
    def both(v):
        return (v[0], v[1], v[2], v[1], v[2])
    return TwoAxisEKFSettings(x0=both(SETTINGS.x0), p0_diag=both(SETTINGS.p0_diag),
                              q_diag=both(SETTINGS.q_diag), r_diag=SETTINGS.r_diag)


def _drive(ekf, rng, n, two_axes=False):
    """Random measurements, controls and scans, with gaps (coast), extra variance and a gate:
    every path of TwoSampleEKF.step. Returns every estimate, P, NIS and rejection."""
    out = []
    for k in range(n):
        u = rng.normal(0.0, 0.3, 2) if two_axes else float(rng.normal(0.0, 0.3))
        if rng.uniform() < 0.1:
            x = ekf.coast(u)
            out.append((x, ekf.P, math.nan, False))
            continue
        psi = (two_axis_scan(SCAN_SEQUENCE_DEG, k) if two_axes
               else SCAN_SEQUENCE_DEG[k % 20])
        v_d = 5.0 + rng.normal(0.0, 0.2) + (3.0 if rng.uniform() < 0.05 else 0.0)  # outliers
        extra = float(rng.uniform(0.0, 1e-3)) if rng.uniform() < 0.5 else 0.0
        x = ekf.step(v_d, u, psi, extra_variance=extra, gate=9.0)
        out.append((x, ekf.P, ekf.nis, ekf.rejected))
    return out


def _assert_same(a, b):
    assert len(a) == len(b)
    for (xa, pa, na, ra), (xb, pb, nb, rb) in zip(a, b, strict=True):
        assert np.array_equal(xa, xb)  # bit for bit, not approximately
        assert np.array_equal(pa, pb)
        assert (math.isnan(na) and math.isnan(nb)) or na == nb
        assert ra == rb


@pytest.mark.parametrize("unit", ["deg", "rad"])
def test_paper_ekf_on_numpy_equals_filterpy_bit_for_bit(unit):
    settings = EKFSettings(**{**SETTINGS.__dict__, "angle_unit": unit})
    ours = _drive(PaperEKF(settings, engine="numpy"), np.random.default_rng(7), 400)
    theirs = _drive(PaperEKF(settings, engine="filterpy"), np.random.default_rng(7), 400)
    _assert_same(ours, theirs)
    assert any(rejected for *_, rejected in ours)  # the gate was exercised


def test_two_axis_ekf_on_numpy_equals_filterpy_bit_for_bit():
    settings = two_axis_settings()
    ours = _drive(TwoAxisEKF(settings, engine="numpy"), np.random.default_rng(8), 300,
                  two_axes=True)
    theirs = _drive(TwoAxisEKF(settings, engine="filterpy"), np.random.default_rng(8), 300,
                    two_axes=True)
    _assert_same(ours, theirs)


def test_the_closed_loop_on_filterpy_writes_the_same_trace(monkeypatch):
    s = from_dict({"duration_s": 6.0, "seed": 4}, "<test>")
    monkeypatch.setattr(paper_ekf, "DEFAULT_ENGINE", "numpy")
    ours = ClosedLoop(World(s), np.random.default_rng(s.seed)).run().filled.copy()
    monkeypatch.setattr(paper_ekf, "DEFAULT_ENGINE", "filterpy")
    loop = ClosedLoop(World(s), np.random.default_rng(s.seed))
    assert type(loop.receiver.tracker.ekf._kf).__name__ == "ExtendedKalmanFilter"  # filterpy's
    theirs = loop.run().filled
    assert np.array_equal(ours, theirs, equal_nan=True)


@pytest.mark.parametrize("engine", ["numpy", "filterpy"])
def test_a_non_finite_innovation_covariance_is_an_error(engine):
    kf = make_filter(engine, 2, 1, 1)
    kf.P = np.array([[np.inf, 0.0], [0.0, 1.0]])
    with pytest.raises(ValueError):
        kf.update(np.array([1.0]), lambda x: np.array([[1.0, 0.0]]),
                  lambda x: np.array([x[0]]))


def test_predict_and_update_are_the_kalman_equations():
    """A linear case by hand: x = [1, 2], P = I, F = [[1, 1], [0, 1]], B = [0, 1], u = 0.5,
    Q = 0.1 I, H = [1, 0], R = 0.5, z = 4."""
    kf = ExtendedKalman(2, 1, 1)
    kf.x, kf.P = np.array([1.0, 2.0]), np.eye(2)
    kf.F, kf.B, kf.Q = np.array([[1.0, 1.0], [0.0, 1.0]]), np.array([[0.0], [1.0]]), 0.1 * np.eye(2)
    kf.predict(np.array([0.5]))
    np.testing.assert_allclose(kf.x, [3.0, 2.5])
    np.testing.assert_allclose(kf.P, [[2.1, 1.0], [1.0, 1.1]])
    kf.update(np.array([4.0]), lambda x: np.array([[1.0, 0.0]]), lambda x: np.array([x[0]]),
              R=np.array([[0.5]]))
    gain = np.array([2.1, 1.0]) / 2.6
    np.testing.assert_allclose(kf.x, np.array([3.0, 2.5]) + gain * 1.0)
    np.testing.assert_allclose(kf.P, (np.eye(2) - np.outer(gain, [1.0, 0.0]))
                               @ np.array([[2.1, 1.0], [1.0, 1.1]]))
    with pytest.raises(ValueError, match="engine"):
        make_filter("torch", 2, 1, 1)
