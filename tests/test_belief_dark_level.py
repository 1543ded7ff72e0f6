"""The belief's level estimate x1_hat through a blockage (fresh20's finding 6, f08: x1_hat
x 2.5 over a 6 s blockage with the true level flat): through a run of dark periods the
exported level stays the posterior mean of L the last lit period left (BeliefTracker._go_dark);
on the tracker alone, with the compiled export and the numpy one alike."""

import math

import numpy as np
import pytest

from uwoc_mj.tracking.belief import BeliefTracker
from uwoc_mj.tracking.readings import Reading


def gaussian_response(theta_deg: float) -> float:
    return math.exp(-0.5 * (theta_deg / 1.5) ** 2)


def _tracker(n_axes: int, kernel: str) -> BeliefTracker:
    return BeliefTracker(n_axes=n_axes, half_fov_deg=3.0, response=gaussian_response,
                         scan_reach_deg=5.0, kernel=kernel, gain_v=1.0)


def _lit(t: BeliefTracker, rng, phi_deg: float = 0.3) -> None:
    """A lit period: the transmitter ``phi_deg`` off the gimbal on each axis, gain 1 V."""
    n = t.n_axes
    v = gaussian_response(math.hypot(*([phi_deg] * n))) * math.exp(rng.normal(0.0, 0.02))
    t.step(Reading(v_d=v, psi_deg=(0.0, 0.0), gimbal_rate_deg=(0.0, 0.0),
                   extra_variance=1e-6, dark=False), [0.0] * n)


@pytest.mark.parametrize("kernel", ["c", "numpy"])
@pytest.mark.parametrize("n_axes", [1, 2])
def test_a_blockage_leaves_the_level_where_the_light_left_it(n_axes, kernel):
    """Lit periods, then 60 coasted (the supervisor's blockage: predict only, the grid
    diffusing): x1_hat stays within 2 % of its level at the last light (it rose x 1.35 on
    one axis, x 1.8 on two, as the diffused weights reached nodes whose L the light read high)."""
    rng = np.random.default_rng(7)
    t = _tracker(n_axes, kernel)
    t.start_from(1.0, [0.3] * n_axes, 1.0)
    for _ in range(20):
        _lit(t, rng)
    before = t.x1_hat()
    spread = float(np.max(t.std_deg))
    for _ in range(60):
        t.coast([0.0] * n_axes)
    assert float(np.max(t.std_deg)) > 1.5 * spread  # the dark did widen the belief
    assert t.x1_hat() == pytest.approx(before, rel=0.02)


@pytest.mark.parametrize("n_axes", [1, 2])
def test_only_the_export_holds_and_the_next_light_takes_the_grids_level(n_axes):
    """Through the dark the grid's own posterior mean of L (gain_v, what the likelihood and
    the supervisor read) moves as before (the export alone holds: the tracker's decisions
    are unchanged); a dark sample taken by step holds it too; the next lit period exports
    the grid's level again."""
    rng = np.random.default_rng(5)
    t = _tracker(n_axes, "numpy")
    t.start_from(1.0, [0.3] * n_axes, 1.0)
    for _ in range(20):
        _lit(t, rng)
    before = t.x1_hat()
    assert before == pytest.approx(t.gain_v, rel=1e-12)
    t.step(Reading(v_d=0.0, psi_deg=(0.0, 0.0), gimbal_rate_deg=(0.0, 0.0),
                   extra_variance=1e-6, dark=True), [0.0] * n_axes)
    for _ in range(40):
        t.coast([0.0] * n_axes)
    assert t.x1_hat() == before and t.x[0] == before
    assert t.gain_v > 1.1 * before  # the grid's mean of L walked in the dark
    _lit(t, rng)
    assert t.x1_hat() == pytest.approx(t.gain_v, rel=1e-12)
