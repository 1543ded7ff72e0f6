"""The data receiver's amplifier's input current noise and input capacitance
(``[receiver.detector]`` ``amplifier_current_noise_fa_rthz``, ``amplifier_input_capacitance_pf``;
docs/photodetector.md, "The data receiver's amplifier"): i_n^2 B beside the white terms, and
C_in beside the photodiode's C_t in the RC pole and the e_n C term, by hand and by quadrature
of the input-referred noise density; both 0 by default, the link's noise and bandwidth then
those of no amplifier named, bit for bit."""

import math

import pytest
from helpers import refused, scenario
from scipy import integrate

from uwoc_mj.design.check import LinkModel
from uwoc_mj.optics.photodetector import Photodetector, noise_variances_a2
from uwoc_mj.sim.hardware import build_link


def _link(channel=None, **detector):
    return build_link(scenario(receiver={"detector": detector}, channel=channel or {}))


def test_the_defaults_leave_the_link_as_it_was():
    plain = _link()
    named = _link(amplifier_current_noise_fa_rthz=0.0, amplifier_input_capacitance_pf=0.0)
    assert named._var0 == plain._var0 and named._en_c_a2 == plain._en_c_a2 == 0.0
    assert named.receiver_bandwidth_hz == plain.receiver_bandwidth_hz
    # the S1223-01's 20 pF at 10 kOhm: 795.8 kHz by hand
    assert plain.receiver_bandwidth_hz == pytest.approx(1 / (2 * math.pi * 1e4 * 20e-12),
                                                        rel=1e-15)


def test_the_current_noise_is_white_by_hand():
    # 1 pA/sqrt(Hz) (a bipolar op-amp) at 100 kb/s: 1e-24 x 1e5 = 1e-19 A^2 more noise,
    # next to the 10 kOhm load's 4kT/R B = 1.65e-24 x 1e5 = 1.65e-19 A^2 (1.28 pA/sqrt(Hz))
    plain, noisy = _link(), _link(amplifier_current_noise_fa_rthz=1000.0)
    assert noisy._var0 - plain._var0 == pytest.approx(1e-19, rel=1e-9)
    assert noisy._en_c_a2 == plain._en_c_a2
    p = 1e-7
    assert plain.data_snr(p) / noisy.data_snr(p) == pytest.approx(
        (plain._var0 + plain._var_per_watt * p + 1e-19) / (plain._var0 + plain._var_per_watt
                                                             * p), rel=1e-12)
    pd = noisy.data_detector
    terms = noise_variances_a2(pd, p)
    assert terms["amplifier_i_n"] == pytest.approx(1e-19, rel=1e-12)
    assert terms["total"] == pytest.approx(sum(v for k, v in terms.items() if k != "total"))
    assert noise_variances_a2(Photodetector(), p)["amplifier_i_n"] == 0.0
    # the check's budget names the row
    s = scenario(receiver={"detector": {"amplifier_current_noise_fa_rthz": 1000.0}})
    rows = [st.name for st in LinkModel(s).budget(5.0).stages if st.name.startswith("noise")]
    assert rows[-1] == "noise: amplifier i_n"
    assert "noise: amplifier i_n" not in [
        st.name for st in LinkModel(scenario()).budget(5.0).stages]


def test_the_input_capacitance_joins_the_pole_and_the_en_c_term_by_quadrature():
    en, ct, cin, r = 5e-9, 20e-12, 5e-12, 1e4
    link = _link({"bit_rate_bps": 1e6}, amplifier_noise_nv_rthz=5.0,
                 amplifier_input_capacitance_pf=5.0)
    # the pole: 1 / (2 pi 10 kOhm 25 pF) = 636.6 kHz by hand
    assert link.receiver_bandwidth_hz == pytest.approx(636_620, rel=1e-5)
    b = 1e6
    whole = integrate.quad(lambda f: en * en * (1 / r ** 2 + (2 * math.pi * f * (ct + cin))
                                                ** 2), 0.0, b, epsabs=0.0, epsrel=1e-12)[0]
    white = en * en * b / r ** 2
    assert link._en_c_a2 == pytest.approx(whole - white, rel=1e-10)
    without = _link({"bit_rate_bps": 1e6}, amplifier_noise_nv_rthz=5.0)
    assert link._en_c_a2 / without._en_c_a2 == pytest.approx((25 / 20) ** 2, rel=1e-12)


@pytest.mark.parametrize("key, value", [("amplifier_current_noise_fa_rthz", -1.0),
                                        ("amplifier_input_capacitance_pf", "'big'")])
def test_a_bad_value_is_refused_naming_file_and_key(tmp_path, capsys, key, value):
    err = refused(tmp_path, capsys, f"[receiver.detector]\n{key} = {value}\n")
    assert f"receiver.detector.{key}" in err
