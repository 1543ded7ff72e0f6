"""Detector parts, the PIN/APD noise model, the concentrator in water, the filter and the solar
background (optics/detectors.py, optics/background.py) against hand calculations, the
published table rows and the existing photodetector model."""

import math

import numpy as np
import pytest
from helpers import scenario

from uwoc_mj.optics import background as bg
from uwoc_mj.optics import detectors as det
from uwoc_mj.optics import photodetector as ph
from uwoc_mj.optics import spectra
from uwoc_mj.sim.hardware import build_link

Q_C = 1.602176634e-19
K_J_K = 1.380649e-23


def test_s1223_table_values_read_back():
    """KPIN1050E02's tabulated photosensitivities (A/W): 660 nm 0.45, 780 0.52, 830 0.54,
    960 0.60 (peak); and the curve reading at 525 nm the simulator uses, 0.36."""
    part = det.PARTS["S1223_01"]
    for wl, r in ((660.0, 0.45), (780.0, 0.52), (830.0, 0.54), (960.0, 0.60)):
        assert part.responsivity_a_w(wl) == r
    tabulated = spectra.S1223_01_RESPONSIVITY[spectra.S1223_01_RESPONSIVITY[:, 2] == 1.0]
    assert tabulated[:, 0].tolist() == [660.0, 780.0, 830.0, 960.0]
    assert part.responsivity_a_w(525.0) == pytest.approx(ph.Photodetector().responsivity_a_w)
    assert part.active_area_m2 == pytest.approx(ph.Photodetector().active_area_m2)
    with pytest.raises(ValueError):
        part.responsivity_a_w(380.0)


def test_responsivity_and_quantum_efficiency():
    # R = eta q lambda / (h c): eta = 1 at 1239.84198 nm is 1 A/W (hc/q = 1239.84198 eV nm).
    assert det.responsivity_from_qe(1.0, 1239.841984) == pytest.approx(1.0, rel=1e-9)
    # S1223-01 at its 960 nm peak, 0.60 A/W: eta = 0.775.
    assert det.qe_from_responsivity(0.60, 960.0) == pytest.approx(0.60 * 1239.841984 / 960.0)
    assert det.responsivity_from_qe(det.qe_from_responsivity(0.36, 525.0), 525.0) == \
        pytest.approx(0.36, rel=1e-14)


def test_excess_noise_factor():
    assert det.excess_noise_factor(100.0, x=0.3) == pytest.approx(100.0 ** 0.3)  # 3.981
    # McIntyre at k = 0.02, M = 150: 0.02 x 150 + 0.98 x (2 - 1/150) = 4.9535 (by hand).
    assert det.excess_noise_factor(150.0, k=0.02) == pytest.approx(3.0 + 0.98 * (2.0 - 1.0 / 150))
    assert det.excess_noise_factor(1.0, k=0.3) == 1.0
    assert det.excess_noise_factor(1.0, x=0.5) == 1.0
    assert det.excess_noise_factor(50.0, k=1.0) == pytest.approx(50.0)  # k = 1: F = M
    assert det.excess_noise_factor(1e6, k=0.0) == pytest.approx(2.0, rel=1e-5)  # k = 0: F -> 2
    with pytest.raises(ValueError):
        det.excess_noise_factor(10.0)
    with pytest.raises(ValueError):
        det.excess_noise_factor(0.5, x=0.3)


def test_apd_noise_terms_by_hand():
    """The one noise formula with an APD's gain M = 50 and excess noise F = 5: every shot term
    is multiplied by M^2 F, thermal noise is not."""
    sig, bkg, dark, thermal = ph.noise_terms_a2(0.5, 1e-6, 2e-6, 1e-9, 300.0, 1e3, 1e6,
                                                gain=50.0, excess_noise=5.0)
    mult = 2.0 * Q_C * 2500.0 * 5.0 * 1e6
    assert sig == pytest.approx(mult * 0.5e-6, rel=1e-14)
    assert bkg == pytest.approx(mult * 1e-6, rel=1e-14)
    assert dark == pytest.approx(mult * 1e-9, rel=1e-14)
    assert thermal == pytest.approx(4.0 * K_J_K * 300.0 * 1e6 / 1e3, rel=1e-14)
    pd = ph.Photodetector(responsivity_a_w=0.5, bandwidth_hz=1e6, load_ohm=1e3,
                          temperature_k=300.0, dark_current_a=1e-9, apd_gain=50.0,
                          excess_noise_factor=5.0, ambient_w_m2=0.0)
    n = ph.noise_variances_a2(pd, 1e-6)
    assert n["signal_shot"] == pytest.approx(sig, rel=1e-14)
    assert n["total"] == pytest.approx(sig + dark + thermal, rel=1e-14)
    assert ph.snr(pd, 1e-6) == pytest.approx((25e-6) ** 2 / (sig + dark + thermal), rel=1e-13)


def test_pin_is_the_m_equals_1_case_of_the_apd_formula():
    """With M = F = 1 the formula gives the PIN photodiode's four textbook terms exactly."""
    pd = ph.Photodetector()
    b, r = pd.bandwidth_hz, pd.responsivity_a_w
    for p in (0.0, 3.1e-8, 1e-5):
        n = ph.noise_variances_a2(pd, p)
        assert n["signal_shot"] == pytest.approx(2 * Q_C * r * p * b, rel=1e-14, abs=0)
        assert n["background_shot"] == pytest.approx(
            2 * Q_C * r * pd.background_power_w * b, rel=1e-14)
        assert n["dark_shot"] == pytest.approx(2 * Q_C * pd.dark_current_a * b, rel=1e-14)
        assert n["thermal"] == pytest.approx(4 * K_J_K * pd.temperature_k * b / pd.load_ohm,
                                             rel=1e-14)


def _snr(power_w, gain, load_ohm=50.0):
    excess = det.excess_noise_factor(gain, k=0.02)
    terms = ph.noise_terms_a2(0.5, power_w, 0.0, 0.0, 300.0, load_ohm, 1e6, gain=gain,
                              excess_noise=excess)
    return (gain * 0.5 * power_w) ** 2 / sum(terms)


def test_apd_gain_helps_only_against_thermal_noise():
    """Thermal-limited: SNR grows about as M^2 / F; shot-limited: it falls as 1/F."""
    weak = [_snr(1e-9, m) for m in (1.0, 10.0, 50.0)]
    assert weak[0] < weak[1] < weak[2]
    strong = [_snr(1.0, m) for m in (1.0, 50.0)]  # thermal noise 0.2 % of the shot noise
    assert strong[1] < strong[0]
    assert strong[0] / strong[1] == pytest.approx(det.excess_noise_factor(50.0, k=0.02),
                                                  rel=5e-3)


def test_detector_kinds_build_their_photodetector():
    """detector = "apd" gives the S12023-10's gain and excess noise; "pin" is M = F = 1."""
    pin = build_link(scenario()).data_detector
    apd = build_link(scenario(receiver={"detector": {"kind": "apd"}})).data_detector
    assert pin.apd_gain == 1.0 and pin.excess_noise_factor == 1.0
    assert apd.apd_gain == 100.0
    assert apd.excess_noise_factor == pytest.approx(100.0 ** 0.3)
    assert apd.amps_per_watt == pytest.approx(100.0 * apd.responsivity_a_w)
    assert apd.responsivity_a_w < pin.responsivity_a_w  # S12023 vs S1223 at 520 nm


def test_apd_parts():
    s12023 = det.PARTS["S12023_10"]
    assert s12023.kind == "apd"
    assert s12023.responsivity_a_w(800.0) == 0.50
    assert s12023.excess_noise_factor() == pytest.approx(100.0 ** 0.3)
    assert s12023.active_area_m2 == pytest.approx(math.pi * 0.25e-6)
    assert s12023.dark_currents_a() == pytest.approx((2e-12, 0.0))
    with pytest.raises(ValueError):
        s12023.responsivity_a_w(525.0)  # no published value below 625 nm: give it yourself
    c309 = det.PARTS["C30902EH"]
    assert c309.responsivity_a_w(830.0) == pytest.approx(77.0 / 150.0)
    assert c309.excess_noise_factor() == pytest.approx(4.9535, abs=1e-4)
    with pytest.raises(ValueError):
        c309.excess_noise_factor(200.0)
    with pytest.raises(ValueError):
        det.PARTS["S1223_01"].excess_noise_factor(10.0)


def test_concentrator_in_water():
    """n_c = 1.5, Psi = 30 deg: 9.0 in air (Kahn & Barry eq. 8), (1.5/1.333)^2/0.25 = 5.06 in
    water, 2.5 dB less."""
    air = det.concentrator_gain(1.5, 30.0)
    wet = det.concentrator_gain(1.5, 30.0, outer_index=1.333)
    assert air == pytest.approx(9.0, rel=1e-14)
    assert wet == pytest.approx((1.5 / 1.333) ** 2 / 0.25, rel=1e-14)
    assert wet == pytest.approx(5.065, abs=1e-3)
    assert 10.0 * math.log10(air / wet) == pytest.approx(2.50, abs=0.01)
    assert det.concentrator_gain(1.5, 30.0, 1.333, incidence_deg=31.0) == 0.0
    # Etendue: g sin^2(Psi) is the same for every field of view (the index ratio squared).
    for psi in (5.0, 20.0, 60.0, 90.0):
        assert det.concentrator_gain(1.5, psi, 1.34) * math.sin(math.radians(psi)) ** 2 == \
            pytest.approx((1.5 / 1.34) ** 2)


def test_band_pass_filter():
    f = det.BandPassFilter(center_nm=520.0, bandwidth_nm=40.0, transmittance=0.9)
    assert f.signal_transmittance(520.0) == 0.9
    assert f.signal_transmittance(540.0) == 0.9
    assert f.signal_transmittance(541.0) == 0.0
    with pytest.raises(ValueError):
        det.BandPassFilter(520.0, 40.0, 1.2)


def test_astm_rows_read_back():
    """ASTM G173-03 global tilt (pvlib's ASTMG173.csv, "global" column) at printed rows."""
    rows = {300.0: 0.0010205, 399.5: 1.1021, 450.0: 1.5595, 525.0: 1.5781, 532.0: 1.5998,
            600.0: 1.4753, 760.0: 0.26604, 800.0: 1.0725}
    for wl, e in rows.items():
        assert bg.surface_spectral_irradiance_w_m2_nm(wl) == e
    assert spectra.ASTM_G173_GLOBAL.shape == (601, 2)
    assert spectra.ASTM_G173_GLOBAL[:, 1].sum() == pytest.approx(sum(
        spectra.ASTM_G173_GLOBAL[:, 1]))  # a plain float table, no NaN
    with pytest.raises(ValueError):
        bg.surface_spectral_irradiance_w_m2_nm(820.0)


def test_jerlov_rows_read_back():
    """Jerlov (1976) Table XXVII as printed: coastal 3 at 525 nm 0.20 (the simulator's K_d),
    oceanic I at 525 nm 0.043, coastal 9 at 525 nm 0.78 (docs/photodetector.md quotes all
    three), oceanic I at 475 nm 0.018."""
    assert bg.kd_per_m("3", 525.0) == 0.20
    assert bg.kd_per_m("I", 525.0) == 0.043
    assert bg.kd_per_m("9", 525.0) == 0.78
    assert bg.kd_per_m("I", 475.0) == 0.018
    assert bg.kd_per_m("3", 512.5) == pytest.approx(0.5 * (0.22 + 0.20))
    assert sum(len(t) for t in spectra.JERLOV_1976_KD.values()) == 158
    with pytest.raises(ValueError):
        bg.kd_per_m("7", 320.0)  # coastal 7 and 9 start at 350 nm
    with pytest.raises(ValueError):
        bg.kd_per_m("X", 500.0)


def test_background_reproduces_the_existing_default_and_its_hand_value():
    """525 nm, 5 m, coastal 3, 40 nm, 30 deg: 1.5781 x 40 x e^-1 x 0.25 = 5.806 W/m^2."""
    e = bg.solar_background_w_m2()
    assert e == pytest.approx(ph.DEFAULT_AMBIENT_W_M2, rel=1e-14)
    assert e == pytest.approx(1.5781 * 40.0 * math.exp(-1.0) * 0.25, rel=1e-14)
    assert bg.solar_background_w_m2(kd=0.2) == pytest.approx(e, rel=1e-14)
    # The band mean over 505-545 nm is 3.1 % below the 525 nm value.
    mean = bg.solar_background_w_m2(band="mean")
    assert mean / e - 1.0 == pytest.approx(-0.031, abs=0.001)
    rows = spectra.ASTM_G173_GLOBAL[(spectra.ASTM_G173_GLOBAL[:, 0] >= 505.0)
                                    & (spectra.ASTM_G173_GLOBAL[:, 0] <= 545.0), 1]
    assert bg.band_mean_irradiance_w_m2_nm(525.0, 40.0) == pytest.approx(
        float(np.trapezoid(rows, dx=1.0)) / 40.0, rel=1e-12)
    # Deeper and narrower is darker; a 10 deg field of view collects sin^2(10)/sin^2(30).
    assert bg.solar_background_w_m2(depth_m=20.0) < e
    assert bg.solar_background_w_m2(fov_half_angle_deg=10.0) == pytest.approx(
        e * math.sin(math.radians(10.0)) ** 2 / 0.25, rel=1e-12)
    assert bg.solar_background_w_m2(450.0, 10.0, "I", 10.0) == pytest.approx(
        1.5595 * 10.0 * math.exp(-0.19) * 0.25, rel=1e-12)
