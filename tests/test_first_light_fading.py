"""A bare photodiode's first-light fit under fading (``supervisor.py``'s FIT, the belief's
``refits_unexplained_light``): a turn lit at every sample that no pointing on the response
explains is refused, the gimbal held and the turn taken again; a turn the response explains
starts the tracker as before. The refusal's chi-square quantile against scipy's."""

import math

import pytest
from scipy.stats import chi2

from uwoc_mj.tracking.belief import BeliefTracker
from uwoc_mj.tracking.readings import Reading
from uwoc_mj.tracking.supervisor import (
    FIT,
    FIT_MISFIT_P,
    HELD,
    TRACK,
    FitSample,
    ResponseTable,
    Supervisor,
    chi2_quantile,
    fit_first_light,
)
from uwoc_mj.tracking.trackers import make_tracker_controllers


def _bare(theta_deg: float) -> float:
    """A bare photodiode: cos theta inside its 30 deg field stop, dark beyond."""
    return math.cos(math.radians(theta_deg)) if theta_deg <= 30.0 else 0.0


def _lens(theta_deg: float) -> float:
    """A lens whose response falls off within the stage's reach (its edge near 2.5 deg)."""
    return 0.5 * (1.0 - math.tanh((theta_deg - 2.5) / 0.3))


#: The fading (I / <I>) over the first-light turn of tests/test_turbulence_hold.py's seed 0
#: (sigma_I^2 = 0.4, 0.2 s coherence), from its trace's ``fading``: the turn's V spans 0.53-1.40
#: of its mean while the cosine moves it by under 2 %.
SEED0_FADING = (0.630, 0.900, 0.529, 0.687, 1.087, 1.402, 0.564, 0.828)

#: The transmitter's pointing error over that turn (deg; the trace's phi, held still here).
PHI_DEG = -1.0


def _supervisor(response=_bare, half_fov_deg: float = 30.0, reach_deg: float = 20.0):
    t = BeliefTracker(n_axes=1, half_fov_deg=half_fov_deg, response=response,
                      scan_reach_deg=reach_deg)
    sup = Supervisor(t, make_tracker_controllers(t), None, n_axes=1,
                     half_fov_deg=half_fov_deg, response=response, rate_limit_deg=27.5,
                     search_after_periods=20, fit_periods=8, fit_at_start=True)
    return t, sup


def _turn(sup, fading, k0: int, psi: float = 0.0):
    """One turn of samples V = 13.8 f cos(phi + psi) (the stage at the angle sent the tick
    before), the gimbal still; (the last tick's drive, the stage's angles sent, psi now)."""
    sent = []
    drive = None
    for j, f in enumerate(fading):
        v = 13.8 * f * _bare(abs(PHI_DEG + psi))
        tick = sup.tick(Reading(v_d=v, psi_deg=(psi, 0.0)), True, [0.0], [0.0], [0.0], 1e-3)
        drive = tick.drive
        u = sup.command(tick, [0.0])
        if drive == "hold":
            assert u == [0.0]
        psi = sup.scan_deg(k0 + j)[0]
        sent.append(psi)
    return drive, sent, psi


def test_a_turn_the_fading_wrote_is_refused_and_taken_again_in_view():
    """Seed 0's faded turn: the fit (the still transmitter's x1 g(theta), 5 % of the signal
    allowed a sample) scores far past the chi-square's 1e-3 quantile at 8 - 2 = 6 degrees
    of freedom (22.5), so the tracker is not started on it (main's fit read 10.8 deg, the
    wrong side of the axis, for -1 deg); the gimbal is held and the next turn keeps the
    in-view radius, 10 deg, at every tick. A turn without fading then starts the tracker
    on the axis's side."""
    t, sup = _supervisor()
    drive, _, psi = _turn(sup, SEED0_FADING, 0)
    assert sup.state == FIT and sup.refits == 1 and not sup.acquired
    assert drive == "hold"
    drive, sent, _ = _turn(sup, (1.0,) * 8, 8, psi)
    assert max(abs(p) for p in sent[:-1]) == pytest.approx(10.0)
    # Tracking from the fit, its first move held by the gate (HELD until the next tick).
    assert sup.state in (TRACK, HELD) and sup.acquired and sup.refits == 1
    assert abs(float(t.G[0] - t.mean[0]) - PHI_DEG) < 5.0  # phi = G - b


def test_the_refusal_is_the_fits_own_score_against_the_chi_square_quantile():
    """The same samples through :func:`fit_first_light`: the faded turn's best score is
    beyond chi2_quantile(1e-3, 6), the unfaded one's far below it (the cosine's few % over a
    10 deg turn explained)."""
    table = ResponseTable(_bare, 80.0)
    psi = [0.0, 7.07, 0.0, -7.07, -10.0, -7.07, 0.0, 7.07]  # seed 0's turn, the stage's angles
    scores = {}
    for name, fading in (("faded", SEED0_FADING), ("calm", (1.0,) * 8)):
        samples = [FitSample(v_d=13.8 * f * _bare(abs(PHI_DEG + p)), psi_deg=(p,),
                             gimbal_deg=(0.0,), qpd=None, variance=1e-3)
                   for f, p in zip(fading, psi, strict=True)]
        scores[name] = fit_first_light(samples, table, 1, 30.0).score
    limit = chi2_quantile(FIT_MISFIT_P, 8 - 1 - 1)
    assert scores["faded"] > 5.0 * limit
    assert scores["calm"] < 0.01 * limit


def test_only_a_circle_with_no_edge_to_ride_refits():
    """The bare photodiode's turn refits; a lens's (its fit reads where the turn crosses the
    edge, which the fading does not move) and a quadrant detector's (no turn) do not."""
    bare, _ = _supervisor()
    lens, lens_sup = _supervisor(_lens, 3.0, 5.0)
    quadrant = BeliefTracker(n_axes=2, half_fov_deg=3.0, response=_lens, scan_reach_deg=5.0,
                             qpd_response=lambda e: math.tanh(math.degrees(e) / 0.8))
    assert bare.refits_unexplained_light
    assert not lens.refits_unexplained_light and not quadrant.refits_unexplained_light
    assert not lens_sup._refits


@pytest.mark.parametrize("dof", [3, 5, 6, 10, 30])
def test_the_chi_square_quantile_is_scipys_within_two_percent(dof):
    """Wilson-Hilferty's cube root against scipy.stats.chi2.isf at p = 1e-3: within 2 % at 3
    degrees of freedom, 1 % from 6 (the fits take 5-6), above it (the refusal rarer)."""
    exact = float(chi2.isf(FIT_MISFIT_P, dof))
    got = chi2_quantile(FIT_MISFIT_P, dof)
    assert exact <= got < exact * (1.02 if dof < 6 else 1.01)
