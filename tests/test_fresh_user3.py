"""A third new user's own scenarios (a harbour, two ROVs, turbulence, starts far off, studies):
what `check` and the summary say before and after a run must agree with what the runs do."""

from __future__ import annotations

import math

import numpy as np
import pytest

import uwoc_mj
from uwoc_mj.design.check import check, fading_outage
from uwoc_mj.scenario import Scenario, from_dict


def _scenario(table: dict, **overrides) -> Scenario:
    s = from_dict(table, "test")
    return s.with_(overrides) if overrides else s


def test_the_fading_outage_is_the_log_normal_probability_of_a_fade_beyond_the_margin():
    """P(h < 10^(-M/10)) for unit-mean log-normal h of scintillation index sigma_I^2, against
    scipy's log-normal and against the channel's own fading process drawn."""
    from scipy.stats import lognorm

    from uwoc_mj.optics.turbulence import lognormal_fading

    for index, margin_db in ((0.4, 4.01), (0.3, 0.19), (0.05, 1.0), (2.0, 10.0)):
        sigma = math.sqrt(math.log(1.0 + index))
        expected = lognorm(s=sigma, scale=math.exp(-sigma**2 / 2)).cdf(10 ** (-margin_db / 10))
        assert fading_outage(index, margin_db) == pytest.approx(expected, rel=1e-12)
    h = lognormal_fading(0.4, 1e-6, 0.1, 50_000, np.random.default_rng(0))
    assert np.mean(h < 10 ** (-0.401)) == pytest.approx(fading_outage(0.4, 4.01), abs=0.004)
    assert fading_outage(0.4, 4.01) == pytest.approx(0.0964, abs=5e-4)  # by hand: Phi(-1.30)
    assert fading_outage(0.0, 3.0) == 0.0


#: The default LED 3.77 m from the bare photodiode in coastal water under strong, fast
#: turbulence (sigma_I^2 = 0.4, coherence 10 ms: nearly a fresh fade every period), the gimbal
#: held: the aligned budget closes with 4.01 dB, which the fading takes away 9.6 % of the time.
FADING = {"name": "fading", "duration_s": 60.0, "transmitter": {"position_m": [4.0, 0.0, 2.0]},
          "channel": {"scintillation_index": 0.4, "coherence_time_s": 0.01},
          "controller": {"kind": "none"}}


def test_a_fading_that_holds_the_data_link_down_part_of_the_time_is_warned_about():
    """The check said feasible and nothing of the turbulence (the paper tracker's warning
    aside) while the fades alone held the data link down a tenth of the time; it now gives the
    share, which the runs (still gimbal, two seeds) measure below the SNR."""
    s = _scenario(FADING)
    result = check(s, motion=False)
    assert result.feasible
    (line,) = [v for v in result.verdict_lines() if "fading" in v]
    assert line.startswith("WARNING: the turbulence's fading (channel.scintillation_index = "
                           "0.4, log-normal) fades the received power by more than the aligned "
                           "margin, 4.01 dB, 9.6% of the time")
    down = np.mean([uwoc_mj.simulate(s, seed=seed).metrics["down_below_snr_fraction"]
                    for seed in (0, 1)])
    assert down == pytest.approx(0.096, abs=0.03)
    calm = check(s.with_({"channel.scintillation_index": 0.01}), motion=False)
    assert not any("fading" in v for v in calm.verdict_lines())


def test_a_fading_that_holds_the_data_link_down_most_of_the_time_is_refused():
    """drift_none's 0.19 dB margin under sigma_I^2 = 0.3: down 57 % of the time by the
    log-normal, 55 % in its run with the gimbal held."""
    from uwoc_mj.resources import find_scenario
    from uwoc_mj.scenario import load

    s = load(find_scenario("drift_none")).with_({"channel.scintillation_index": 0.3,
                                                 "controller.kind": "none", "duration_s": 30.0})
    result = check(s, motion=False)
    assert not result.feasible
    assert any(v.startswith("INFEASIBLE: the turbulence's fading") and "56.7% of the time" in v
               for v in result.verdict_lines())
    assert uwoc_mj.simulate(s).metrics["down_below_snr_fraction"] > 0.5
