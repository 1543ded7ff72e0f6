"""The paper chain's detector noise from constants read once: the variance is the detector's
noise formula (``Photodetector.noise_terms_a2`` at the pointing sample's bandwidth, scaled to
paper volts) bit for bit at every signal, and the noise floor its square root at none; the
data link's verdict, its SNR and rate written out, the same as through its methods."""

import math

import numpy as np
import pytest

from uwoc_mj.optics import photodetector as ph
from uwoc_mj.optics.chains import ChainContext, PaperChain

DETECTORS = [ph.Photodetector(), ph.Photodetector(ambient_w_m2=3.0, dark_current_a=2e-9),
             ph.Photodetector(apd_gain=50.0, excess_noise_factor=4.0, ambient_w_m2=0.5,
                              load_ohm=1e6, temperature_k=280.0)]


def _formula(chain: PaperChain, signal_v: float) -> float:
    """The variance as the detector's formula gives it (paper volts^2)."""
    pd = chain.context.detector
    power = max(signal_v, 0.0) / chain.volts_per_watt
    terms = pd.noise_terms_a2(power, bandwidth_hz=chain.context.bandwidth_hz)
    var_i = terms[0] + terms[1] + terms[2] + terms[3]
    scale = chain.volts_per_watt / pd.amps_per_watt
    return var_i * scale * scale


@pytest.mark.parametrize("detector", DETECTORS)
@pytest.mark.parametrize("period_s", [0.1, 0.013])
def test_the_detector_noise_is_the_formula_bit_for_bit(detector, period_s):
    chain = PaperChain(PaperChain.Config(noise_model="photodetector"),
                       ChainContext(detector, watts_per_unit=3.7e-9, period_s=period_s))
    rng = np.random.default_rng(5)
    signals = np.concatenate([[0.0, -1.0, 1e-300, 5.0], 10.0 ** rng.uniform(-9, 2, 3000)])
    for v in signals.tolist():
        assert chain.noise_variance(v) == _formula(chain, v)
    assert chain.noise_floor_v() == math.sqrt(_formula(chain, 0.0))
    assert math.isnan(chain.noise_variance(math.nan)) == math.isnan(_formula(chain, math.nan))


def test_the_gaussian_noise_is_r_sys():
    chain = PaperChain(PaperChain.Config(noise_variance=0.0123),
                       ChainContext(DETECTORS[0], watts_per_unit=3.7e-9, period_s=0.1))
    std = math.sqrt(0.0123)
    assert chain.noise_variance(4.0) == std * std and chain.noise_floor_v() == math.sqrt(
        std * std)


def test_a_sample_reads_the_detectors_constants_once(monkeypatch):
    """Building the chain reads the detector's noise terms; its variances and floor, asked
    several times a period, do not evaluate them again."""
    chain = PaperChain(PaperChain.Config(noise_model="photodetector"),
                       ChainContext(DETECTORS[1], watts_per_unit=3.7e-9, period_s=0.1))
    calls = []
    original = ph.Photodetector.noise_terms_a2
    monkeypatch.setattr(ph.Photodetector, "noise_terms_a2",
                        lambda self, *a, **k: calls.append(a) or original(self, *a, **k))
    for v in (0.0, 0.5, 3.0):
        chain.noise_variance(v)
        chain.noise_floor_v()
        chain.read(v, 0.0, 0.1)
    assert calls == []


def test_the_links_verdict_is_its_snr_and_rate_bit_for_bit():
    """Link.judge without jitter: the SNR of ``data_snr`` and the rate of
    ``achievable_rate_bps`` (written out in judge), the BER of the OOK formula."""
    from helpers import scenario

    from uwoc_mj.runner import Run

    for channel in ({}, {"bit_rate_bps": 3e7, "ambient_w_m2": 2.0}):
        link = Run(scenario(duration_s=0.2, channel=channel)).loop.receiver.link
        assert link.jitter_rad == 0.0
        for p in np.concatenate([[0.0], 10.0 ** np.random.default_rng(2).uniform(-14, -3, 500)]):
            v = link.judge(float(p), 5.0, 0.1)
            snr = link.data_snr(float(p))
            assert v.snr == snr and v.rate_bps == link.achievable_rate_bps(snr)
            assert v.ber == 0.5 * math.erfc(math.sqrt(snr * 0.125))
            assert v.meets == (snr >= link.required_snr and link.rate_fits)
            assert v.met_fraction == float(v.meets)
