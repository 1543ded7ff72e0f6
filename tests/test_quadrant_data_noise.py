"""A quadrant receiver's data signal is its four quadrants' sum, each quadrant through its own
load and amplifier (docs/photodetector.md, "Saturation"), so the sum carries four thermal
noises 4 k T B / R_L (and four of any amplifier noise), not one (fresh18, 25 Dec 2026: the
data link counted one amplifier's, 6 dB of SNR too much where the thermal term dominates).
The numbers here are computed by hand from the constants, not by the package's noise formula.
"""

import math

import pytest

from uwoc_mj.optics.photodetector import Photodetector, noise_variances_a2
from uwoc_mj.scenario import from_dict
from uwoc_mj.sim.hardware import build_link

Q = 1.602176634e-19
K = 1.380649e-23


def _laser(optics: str, **detector) -> dict:
    """A 50 uW, 2 deg laser into the 12.7 mm lens (or the quadrant behind it), night."""
    return dict(water={"attenuation_per_m": 0.398},
                transmitter={"position_m": [6.229, 0.0, 2.0], "beam": "gaussian",
                             "divergence_deg": 2.0, "beam_waist_m": 0.002,
                             "optical_power_w": 5e-5, "wavelength_nm": 530.0},
                receiver={"optics": optics, "axes": ["pan", "tilt"],
                          **({"detector": detector} if detector else {})},
                channel={"model": "physical", "sunlight": 0.0})


def _by_hand(power_w: float, amplifiers: int, en=0.0, i_n=0.0, c_t=20e-12,
             r=0.364, b=1e5, r_l=1e4, t=298.15, i_d=1e-10) -> float:
    """(R P)^2 over the noise: the detector's shot noise once, each amplifier's own."""
    shot = 2 * Q * r * power_w * b + 2 * Q * i_d * b
    per_amp = (4 * K * t * b / r_l + en**2 * b / r_l**2
               + (2 * math.pi * c_t * en)**2 * b**3 / 3 + i_n**2 * b)
    return (r * power_w)**2 / (shot + amplifiers * per_amp)


@pytest.mark.parametrize("p", [1e-9, 7.6e-9, 1e-6])
def test_a_quadrant_receivers_data_snr_counts_four_amplifiers(p):
    quad = build_link(from_dict(_laser("quadrant")))
    lens = build_link(from_dict(_laser("lens")))
    assert quad.data_snr(p) == pytest.approx(_by_hand(p, 4), rel=1e-9)
    assert lens.data_snr(p) == pytest.approx(_by_hand(p, 1), rel=1e-9)
    # thermal-limited at 1 nW: 4 amplifiers cost 10 log10(4) = 6.02 dB of electrical SNR
    if p == 1e-9:
        assert 10 * math.log10(lens.data_snr(p) / quad.data_snr(p)) == pytest.approx(
            6.02, abs=0.01)


def test_the_module_snr_and_the_link_agree_for_a_quadrant_receiver():
    """metrics.json's snr_db (photodetector.snr) and the trace's (Link) are one formula."""
    from uwoc_mj.optics.photodetector import snr
    quad = build_link(from_dict(_laser("quadrant")))
    for p in (1e-9, 3e-8, 2e-6):
        assert snr(quad.data_detector, p) == pytest.approx(quad.data_snr(p), rel=1e-12)
    terms = noise_variances_a2(quad.data_detector, 0.0)
    assert terms["thermal"] == pytest.approx(4 * 4 * K * 298.15 * 1e5 / 1e4, rel=1e-12)


def test_the_amplifier_noise_is_counted_once_an_amplifier():
    """e_n (white and across C_t) and i_n, four times on a quadrant receiver."""
    keys = {"amplifier_noise_nv_rthz": 5.0, "amplifier_current_noise_fa_rthz": 500.0}
    quad = build_link(from_dict(_laser("quadrant", **keys)))
    lens = build_link(from_dict(_laser("lens", **keys)))
    p = 5e-9
    assert quad.data_snr(p) == pytest.approx(_by_hand(p, 4, en=5e-9, i_n=5e-13), rel=1e-9)
    assert lens.data_snr(p) == pytest.approx(_by_hand(p, 1, en=5e-9, i_n=5e-13), rel=1e-9)


def test_the_check_shows_four_amplifiers_thermal_noise():
    from uwoc_mj.design.check import check
    report = check(from_dict(_laser("quadrant")), motion=False)
    rows = {s.name: s.value for s in report.aligned.stages}
    assert "noise: thermal (4 amplifiers)" in rows
    p = report.aligned.received_power_w
    assert report.aligned.snr_db == pytest.approx(10 * math.log10(_by_hand(p, 4)), abs=1e-6)


def test_one_amplifier_by_default_and_a_bad_count_refused():
    assert Photodetector().amplifiers == 1
    with pytest.raises(ValueError, match="amplifiers"):
        Photodetector(amplifiers=0)
