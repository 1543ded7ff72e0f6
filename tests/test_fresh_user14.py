"""A fourteenth new user's round (an optical-communication researcher's own links): what it
found wrong.

A faint 0.05 deg laser with 300 urad of pointing jitter, 15 m of clear ocean into a quadrant
receiver at night, 1 Mb/s: the check's budget at the mean power (the jitter-widened beam)
closed with +2.69 dB and it said "feasible", while the run, which judges each step by the BER
averaged over the jitter (docs/optics.md, ``optics/jitter.py``), was down below the SNR at
every step (the average BER 2.7e-3 against 1e-3: the rare deep fades dominate), and its
summary said the check "found no reason for the shortfall". The check now judges the aligned
link over the jitter as the run does, and names the power that brings it up. (Since fresh18,
25 Dec 2026, a quadrant receiver's data signal carries its four amplifiers' thermal noise, so
the user's 5 uW no longer closes even at the mean power: the link here is 10 uW, which closes
there with the same +2.69 dB.)

A SiPM entered as an ``apd`` (docs/photodetector.md) and an S12023-10 run at M = 50 showed
that the APD's default dark current did not follow ``apd_gain``: it stayed the part's total at
M = 100, so the primary current was taken as 0.2 nA / M (twice the part's at M = 50, a tenth at
M = 1000). It is the part's 2 pA primary now, whatever the gain. And a number given as a
boolean or a string was quoted in Python's spelling (``True``, ``'50 mW'``), not the file's."""

from __future__ import annotations

import math

import numpy as np
from scipy.special import erfc

import uwoc_mj

Q_E, K_B = 1.602176634e-19, 1.380649e-23

#: The user's link (tmp_fresh14/s14_jitter_margin.toml), 1 s.
JITTERED = {"name": "jittered", "duration_s": 1.0,
            "water": {"preset": "clear_ocean"},
            "transmitter": {"position_m": [15.2, 0.0, 2.0], "beam": "gaussian",
                            "divergence_deg": 0.05, "optical_power_w": 1e-5,
                            "wavelength_nm": 532.0, "pointing_jitter_urad": 300.0},
            "receiver": {"optics": "quadrant", "axes": ["pan", "tilt"],
                         "detector": {"load_ohm": 1000.0}},
            "channel": {"model": "physical", "bit_rate_bps": 1e6, "sunlight": 0.0},
            "estimator": {"kind": "quadrant"}}
STILL = {"controller.kind": "none", "estimator.kind": "still"}


def _with_tx(**tx):
    return {**JITTERED, "transmitter": {**JITTERED["transmitter"], **tx}}


def _jitter_verdicts(checked):
    return [v for v in checked.verdicts if "pointing jitter" in v.reason]


def _hand_average_ber(power_w, distance_m):
    """By hand, independently of ``optics/jitter.py`` (a Gauss-Laguerre rule and Marcum's Q
    there): the Gaussian's power in the lens's disc at each radial offset r by a polar
    midpoint sum over the disc, the Rayleigh density of r (per-axis sigma = d sigma_j) on a
    fine grid, the S1223-01's responsivity at 532 nm (0.34 + 0.04 x 32 / 50 A/W), its 0.1 nA
    dark current and the thermal noise of the quadrant receiver's four 1 kOhm loads (their
    amplifiers' outputs summed into the data signal) at 1 Mb/s; c(532) = 0.1515 /m for
    clear_ocean (docs/optics.md's table) and the filter's 0.9."""
    a, d, c, tf = 0.00635, distance_m, 0.1515, 0.9
    w = math.hypot(1e-3, d * math.tan(math.radians(0.05)))
    sigma = d * 300e-6
    resp, bw, load, temp, dark = 0.34 + 0.04 * 32 / 50, 1e6, 1e3, 298.15, 1e-10
    rho = (np.arange(200) + 0.5) / 200 * a
    phi = (np.arange(128) + 0.5) / 128 * 2 * np.pi
    rr, pp = np.meshgrid(rho, phi)

    def fraction(r):
        x, y = rr * np.cos(pp) + r, rr * np.sin(pp)
        irr = 2 / (np.pi * w * w) * np.exp(-2 * (x * x + y * y) / (w * w))
        return float((irr * rr).sum() * (a / 200) * (2 * np.pi / 128))

    r = np.linspace(0.0, 8 * sigma, 1601)
    pdf = r / sigma ** 2 * np.exp(-r * r / (2 * sigma * sigma))
    frac = np.array([fraction(x) for x in r])
    weff2 = w * w + 4 * d * d * (300e-6) ** 2
    mean_frac = 1 - math.exp(-2 * a * a / weff2)  # on axis: the mean over the jitter, exact
    p = power_w * frac / mean_frac  # the step's mean power spread over the jitter states
    current = resp * p
    var = 2 * Q_E * (current + dark) * bw + 4 * (4 * K_B * temp * bw / load)
    ber = 0.5 * erfc(np.sqrt(current * current / var / 8))
    return float(np.trapezoid(ber * pdf, r)), float(np.trapezoid(pdf, r)), \
        1e-5 * mean_frac * math.exp(-c * d) * tf


def test_the_check_refuses_a_link_the_jitter_holds_below_its_ber_on_average():
    checked = uwoc_mj.check(JITTERED, motion=False)
    aligned = checked.aligned
    ber, mass, hand_power = _hand_average_ber(aligned.received_power_w, aligned.distance_m)
    assert abs(mass - 1.0) < 1e-5  # the Rayleigh grid holds the whole density
    # the budget at the mean power: the hand's 0.05 deg beam widened by the jitter
    assert abs(aligned.received_power_w / hand_power - 1.0) < 2e-3
    assert aligned.margin_db > 2.5  # it closes at the mean power ...
    (verdict,) = _jitter_verdicts(checked)  # ... and is refused all the same
    assert verdict.level == "infeasible" and not checked.feasible
    # the average BER the verdict states is the hand's (2.7e-3) to within a few per cent
    stated = float(verdict.reason.split("averaged over it at ")[1].split(",")[0])
    assert ber > 2e-3 and abs(stated / ber - 1.0) < 0.05
    assert "raise transmitter.optical_power_w from 1e-05 W to >= 1.47e-05 W" in verdict.change
    assert "transmitter.pointing_jitter_urad" in verdict.change


def test_the_power_the_verdict_names_brings_the_run_up_and_a_little_less_does_not():
    below = uwoc_mj.simulate(_with_tx(optical_power_w=1.44e-5), overrides=STILL).metrics
    named = uwoc_mj.simulate(_with_tx(optical_power_w=1.47e-5), overrides=STILL).metrics
    assert below["link_up_fraction"] == 0.0 and below["down_below_snr_fraction"] == 1.0
    assert named["link_up_fraction"] == 1.0
    assert not _jitter_verdicts(uwoc_mj.check(_with_tx(optical_power_w=1.47e-5),
                                              motion=False))


def test_no_jitter_verdict_without_jitter_or_with_margin_to_spare():
    assert not _jitter_verdicts(uwoc_mj.check(_with_tx(pointing_jitter_urad=0.0), motion=False))
    ample = uwoc_mj.check(_with_tx(optical_power_w=5e-4), motion=False)
    assert ample.feasible and not _jitter_verdicts(ample)


def _apd(**detector):
    return {"receiver": {"detector": {"kind": "apd", **detector}},
            "channel": {"sunlight": 0.0, "bit_rate_bps": 1e6}}


def test_the_apds_default_dark_current_follows_its_gain():
    """At ``apd_gain = 50`` the default dark current stayed the S12023-10's total at M = 100,
    0.2 nA, so the primary current the noise multiplies was taken as 0.2 nA / 50 = 4 pA, twice
    the part's 2 pA (and a tenth of it at M = 1000): the data sheet's 0.2 nA at M = 100 is
    2 pA multiplied by 100, and the primary current does not change with the bias."""
    from uwoc_mj.scenario import from_dict
    from uwoc_mj.sim.hardware import build_link

    by_default = {m: build_link(from_dict(_apd(apd_gain=m))) for m in (100.0, 50.0, 1000.0)}
    for m, link in by_default.items():
        assert link.data_detector.dark_current_a == 0.2e-9 / 100.0, m  # 2 pA, whatever M
    given = build_link(from_dict(_apd(apd_gain=50.0, dark_current_a=0.2e-9)))
    assert given.data_detector.dark_current_a == 0.2e-9 / 50.0  # a total given at M = 50
    # the dark shot noise by hand at M = 50, F = 50^0.3, 1 Mb/s: 2 q M^2 F I_db B
    m, f, b = 50.0, 50.0 ** 0.3, 1e6
    hand = 2 * Q_E * m * m * f * 2e-12 * b
    checked = uwoc_mj.check(_apd(apd_gain=50.0), motion=False)
    (row,) = [st for st in checked.aligned.stages if st.name == "noise: dark shot"]
    assert f"{hand:.3g}" in row.value  # 1.03e-20 A^2; 2.06e-20 before


def test_a_number_given_as_something_else_is_quoted_as_the_file_wrote_it(tmp_path, capsys):
    """``optical_power_w = true`` said "expected a number, got True" (Python's spelling, not
    the file's), and a quoted string came back in Python's quotes."""
    from uwoc_mj.cli import main

    for text, written in (("optical_power_w = true", "got true"),
                          ('optical_power_w = "50 mW"', 'got "50 mW" (the unit is in the '
                           "key's name, W: write 0.05 for 50 mW)"),  # the hint: fresh19
                          ("position_m = false", "got false")):
        path = tmp_path / "bad.toml"
        path.write_text(f"[transmitter]\n{text}\n")
        assert main(["check", str(path)]) == 2
        err = capsys.readouterr().err
        assert err.strip().endswith(written), err
        assert "Traceback" not in err
