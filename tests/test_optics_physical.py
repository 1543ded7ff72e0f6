"""Optics no lens can be (docs/optics.md, "Optics no lens can be"): the fastest lens, the
diffraction limit of its blur spot, and a concentrator that concentrates, each checked against
an independent number (the Bessel function's first zero from scipy, Snell's law by hand) and
at its boundary, both sides."""

from __future__ import annotations

import math

import pytest
from scipy.special import jn_zeros

from uwoc_mj.errors import UserInputError
from uwoc_mj.optics import seawater
from uwoc_mj.optics.receivers import RECEIVERS, diffraction_spot_m, min_f_number
from uwoc_mj.resources import scenarios_dir
from uwoc_mj.scenario import from_dict, load


def _lens(kind="lens", **keys):
    return RECEIVERS.config(kind)(**keys)


def test_the_airy_disc_is_the_bessel_functions_first_zero():
    # The Airy pattern's first dark ring: J1(x) = 0 at x = k NA r, so r = j_11 lambda /
    # (2 pi NA) with j_11 = 3.8317 (scipy), and NA = n_w D / (2 f) on the image side.
    wavelength_nm, f, d, n = 520.0, 0.02, 0.0127, 1.342
    na = n * d / (2 * f)
    radius = jn_zeros(1, 1)[0] * wavelength_nm * 1e-9 / (2 * math.pi * na)
    assert diffraction_spot_m(f, d, wavelength_nm, n) == pytest.approx(2 * radius, rel=1e-3)
    # by hand: 2.44 * 520e-9 * 0.02 / (1.342 * 0.0127) = 1.489e-6 m
    assert diffraction_spot_m(f, d, wavelength_nm, n) == pytest.approx(1.489e-6, rel=1e-3)


def _table(receiver: dict, wavelength_nm: float = 520.0) -> dict:
    return {"transmitter": {"wavelength_nm": wavelength_nm}, "receiver": receiver}


def test_the_fastest_lens_behind_a_flat_port_is_half_the_waters_index():
    """Independent of the package: a lens in air (focal length f_a, aperture D) behind a
    flat port. A ray in the water at psi enters the air at asin(n_w sin psi) (Snell) and lands
    at f_a tan of that, so the model's f (image height f tan psi) is its slope at psi -> 0,
    n_w f_a (a central difference here); the lens's own marginal ray leaves it at sin u' =
    D / (2 f_a) (Abbe's sine condition, the image in air), at most 1: f_a >= D / 2, so
    f / D >= n_w / 2, 0.671 at 520 nm. The image-side NA n_w D / (2 f) is 1 there."""
    n = float(seawater.refractive_index(520.0))
    d, f_air, h = 0.0127, 0.0127 / 2, 1e-6
    height = [f_air * math.tan(math.asin(n * math.sin(p))) for p in (-h, h)]
    f_water = (height[1] - height[0]) / (math.tan(h) - math.tan(-h))
    assert f_water == pytest.approx(n * f_air, rel=1e-9)
    assert min_f_number(n) == pytest.approx(f_water / d, rel=1e-9)
    assert min_f_number(n) == pytest.approx(0.6710, abs=1e-4)
    assert n * d / (2 * min_f_number(n) * d) == pytest.approx(1.0)
    # a detector immersed in the water (n_i = n_w) would take f/0.5: not this model's
    assert min_f_number(n, image_index=n) == pytest.approx(0.5)


@pytest.mark.parametrize("kind", ["lens", "quadrant"])
def test_the_fastest_lens_is_refused_on_both_sides_of_the_limit(kind):
    d = 0.0127
    for wavelength in (400.0, 520.0, 700.0):
        fastest = float(seawater.refractive_index(wavelength)) / 2
        at = {"optics": kind, "aperture_diameter_m": d}
        s = from_dict(_table({**at, "focal_length_m": 1.0001 * fastest * d}, wavelength),
                      "t.toml")
        assert s.receiver.optics.focal_length_m == pytest.approx(1.0001 * fastest * d)
        with pytest.raises(UserInputError, match=(
                rf"t\.toml: receiver\.focal_length_m: expected an f-number .* at least n_w "
                rf"/ 2 = {fastest:.4g}, .*detector in air.*{wavelength:g} nm.*f >= "
                rf"{fastest * d:.4g} m; got .*\(f/{0.9999 * fastest:.3g}\)$")):
            from_dict(_table({**at, "focal_length_m": 0.9999 * fastest * d}, wavelength),
                      "t.toml")
    # f/0.6, which the bound for a detector in water (f/0.5) let run before, is refused
    with pytest.raises(UserInputError, match=r"receiver\.focal_length_m: .*f/0\.6\)"):
        from_dict(_table({"optics": kind, "aperture_diameter_m": d,
                          "focal_length_m": 0.6 * d}), "t.toml")
    # the limit depends on the wavelength (the water's index): f/0.671 runs at 700 nm
    # (n_w / 2 = 0.668) and not at 400 nm (0.675)
    lens = {"optics": kind, "aperture_diameter_m": d, "focal_length_m": 0.671 * d}
    from_dict(_table(lens, 700.0), "t.toml")
    with pytest.raises(UserInputError, match="f-number"):
        from_dict(_table(lens, 400.0), "t.toml")


def test_a_spot_below_the_diffraction_limit_is_refused_and_one_at_it_accepted():
    n = float(seawater.refractive_index(450.0))
    airy = 2.44 * 450e-9 * 0.03 / (n * 0.02)  # by hand, the formula's own numbers
    receiver = {"optics": "quadrant", "focal_length_m": 0.03, "aperture_diameter_m": 0.02}
    with pytest.raises(UserInputError, match=r"receiver\.spot_diameter_m: .*diffraction limit"):
        from_dict(_table({**receiver, "spot_diameter_m": 0.99 * airy}, 450.0), "t.toml")
    s = from_dict(_table({**receiver, "spot_diameter_m": 1.01 * airy}, 450.0), "t.toml")
    assert s.receiver.optics.spot_diameter_m == pytest.approx(1.01 * airy)
    # a longer wavelength has a larger limit: the same spot refused at 700 nm
    with pytest.raises(UserInputError, match="diffraction limit"):
        from_dict(_table({**receiver, "spot_diameter_m": 1.01 * airy}, 700.0), "t.toml")


def test_a_concentrator_must_concentrate_its_boundary_is_snells():
    # An ideal concentrator's gain (n_c / n_w)^2 / sin^2 Psi is at least 1 while
    # n_w sin Psi <= n_c: an air-filled one (n_c = 1) in water of 1.333 takes at most
    # asin(1 / 1.333) = 48.6 deg (the critical angle, by hand).
    critical = math.degrees(math.asin(1.0 / 1.333))
    assert critical == pytest.approx(48.6, abs=0.05)
    conc = {"index": 1.0, "water_index": 1.333}
    s = from_dict(_table({"concentrator": {**conc, "half_angle_deg": critical - 0.1}}),
                  where="t.toml")
    assert s.receiver.optics.concentrator.half_angle_deg == pytest.approx(critical - 0.1)
    # 1 / (1.333^2 sin^2 49.1 deg) = 0.985, by hand
    with pytest.raises(UserInputError, match=r"concentrator\.half_angle_deg: .*gain 0\.985"):
        from_dict(_table({"concentrator": {**conc, "half_angle_deg": critical + 0.5}}),
                  where="t.toml")


def test_every_shipped_scenario_is_an_optics_physics_allows():
    for path in sorted(scenarios_dir().glob("*.toml")):
        load(path)  # raises on an impossible lens, spot or concentrator
