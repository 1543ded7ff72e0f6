"""A run of dark samples on a bare photodiode's belief (``BeliefTracker._dark_floor``): a
blockage is paid for once, at the run's first dark sample, not once a sample; the compiled
kernel and the numpy reference the same; and fresh14's s07 (a box across the line of sight,
benchmarks/unseen/) coasted through where the gimbal slewed 41 deg on a278edd."""

import math
from pathlib import Path

import numpy as np
import pytest

import uwoc_mj
from uwoc_mj.tracking import belief
from uwoc_mj.tracking.belief import BeliefTracker
from uwoc_mj.tracking.readings import Reading

CORPUS = Path(__file__).resolve().parents[1] / "benchmarks" / "unseen"


def _bare(theta_deg: float) -> float:
    return math.cos(math.radians(theta_deg)) if theta_deg <= 30.0 else 0.0


def _lens(theta_deg: float) -> float:
    return 0.5 * (1.0 - math.tanh((theta_deg - 2.5) / 0.3))


def _started(kernel: str = "c", std_deg: float = 9.0) -> BeliefTracker:
    t = BeliefTracker(n_axes=1, half_fov_deg=30.0, response=_bare, scan_reach_deg=20.0,
                      kernel=kernel)
    t.start_from(1.0, [0.0], std_deg)
    return t


def _lit(t: BeliefTracker) -> Reading:
    return Reading(v_d=math.cos(math.radians(2.0)), psi_deg=(2.0, 0.0),
                   extra_variance=1e-6)


DARK = Reading(v_d=0.0, psi_deg=(-1.3, 0.0), extra_variance=1e-6, dark=True)


def test_the_blockage_is_paid_for_once_at_the_runs_first_dark_sample():
    t = _started()
    seen = []
    probability = t._dark_probability

    def spy(reading):
        seen.append(probability(reading))
        return seen[-1]

    t._dark_probability = spy
    t.step(_lit(t), [0.0])
    assert t.blocked_share is None
    floors, shares = [], []
    for _ in range(3):
        floor = t._dark_floor
        t._dark_floor = lambda reading, f=floor: floors.append(f(reading)) or floors[-1]
        t.step(DARK, [0.0])
        del t._dark_floor
        shares.append(t.blocked_share)
    eps = belief.OUTLIER
    p = seen
    # the onset: the floor as for any sample, b = eps / (eps + p)
    assert floors[0] == eps and shares[0] == pytest.approx(eps / (eps + p[0]), rel=1e-12)
    # after it: the floor b / (1 - b), b <- b / (b + (1 - b) p)
    for k in (1, 2):
        b = shares[k - 1]
        assert floors[k] == pytest.approx(b / (1.0 - b), rel=1e-12)
        assert shares[k] == pytest.approx(b / (b + (1.0 - b) * p[k]), rel=1e-12)
    assert t.outlier == eps  # the floor is the update's only
    t.step(_lit(t), [0.0])
    assert t.blocked_share is None


def test_a_run_of_dark_samples_leaves_a_wide_prior_wide():
    """Three dark samples with the detector near where the light was: with the floor once a
    sample (1e-3 cubed) the grid's tail beyond the 30 deg stop became the posterior, its
    std under a degree; paid for once, the prior stays about as it was."""
    t = _started(std_deg=6.0)
    t.step(_lit(t), [0.0])
    before, sure = math.sqrt(t.var[0]), t.confidence
    for _ in range(3):
        t.step(DARK, [0.0])
    assert abs(t.mean[0]) < 1.0 and math.sqrt(t.var[0]) > 0.8 * before
    assert t.blocked_share > 0.99 and t.confidence <= sure  # the darks made it no surer
    compounded = _started(std_deg=6.0)
    compounded.step(_lit(compounded), [0.0])
    compounded._dark_floor = lambda reading: compounded.outlier  # the floor every sample
    for _ in range(3):
        compounded.step(DARK, [0.0])
    assert math.sqrt(compounded.var[0]) < 0.3 * before  # the tail's sliver
    assert abs(compounded.mean[0]) > 25.0 and compounded.confidence == 1.0


def test_the_compiled_kernel_and_the_reference_agree_on_a_run_of_dark_samples():
    c, ref = _started("c"), _started("numpy")
    for reading in (_lit(c), DARK, DARK, DARK, _lit(c), DARK):
        c.step(reading, [0.0])
        ref.step(reading, [0.0])
        np.testing.assert_allclose(c.W, ref.W, rtol=0.0, atol=1e-12 * float(np.max(ref.W)))
        assert c.mean[0] == pytest.approx(ref.mean[0], rel=1e-12, abs=1e-12)
        assert c.blocked_share == ref.blocked_share or c.blocked_share == pytest.approx(
            ref.blocked_share, rel=1e-12)


def test_a_lens_takes_its_dark_samples_as_before():
    """A lens's circle rides its edge: a dark sample is where the transmitter is not, the
    floor the outlier's every sample, no blockage share kept."""
    t = BeliefTracker(n_axes=1, half_fov_deg=3.0, response=_lens, scan_reach_deg=5.0)
    t.start_from(1.0, [0.0], 0.5)
    t.step(Reading(v_d=0.0, psi_deg=(1.0, 0.0), extra_variance=1e-6, dark=True), [0.0])
    assert t.blocked_share is None


def test_a_box_across_a_bare_photodiodes_line_of_sight_is_coasted_through():
    """fresh14's s07 with the belief: a box across the line of sight from 5.3 s. On a278edd
    three dark samples left the posterior at +30.03 deg, std 0.78 deg (c = 1) and the gimbal
    slewed 41.0 deg off in 0.4 s (in view 0.715 of the 20 s run, the still gimbal 1.000)."""
    result = uwoc_mj.simulate(str(CORPUS / "fresh14_s07_bubbles_obstacle.toml"),
                              overrides={"estimator.kind": "belief", "duration_s": 8.0})
    trace = result.trace
    assert int(np.sum(trace["clear_fraction"] == 0.0)) >= 5  # the box is across the sight
    assert float(np.max(np.abs(np.degrees(trace["phi_rad"])))) < 2.0
    assert float(np.mean(trace["pointing_loss_db"] < 10.0)) == 1.0
