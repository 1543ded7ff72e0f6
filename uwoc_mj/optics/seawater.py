"""Seawater's optical properties against wavelength: a(lambda), b(lambda), c = a + b, b_b and
the sunlight's diffuse attenuation K_d.

Pure numpy/scipy; no MuJoCo. Wavelengths in nm (vacuum), coefficients in 1/m. The four
presets of ``water.py`` (pure_sea, clear_ocean, coastal, turbid_harbor) are tabulated near
520-530 nm only; this module gives each a spectrum, fitted so that its published c is
reproduced exactly at ``REFERENCE_WAVELENGTH_NM`` = 530 nm, the wavelength of Petzold's
measurements (T. J. Petzold, "Volume scattering functions for selected ocean waters",
SIO Ref. 72-78, 1972; the station table in tishibashi-cpu/jerlov, petzold1972_stations.csv,
gives 530 nm for every station, and clear_ocean and coastal are its AUTEC 8 and HAOCE 11 rows).

Pure water (``pure_water_absorption_per_m``, valid 300-800 nm): Pope & Fry (1997) Table 3
over its printed 380-727.5 nm, Smith & Baker (1981) Table I at 300-370 nm and 730-800 nm
(``spectra.py`` has both tables and their sources), linear between rows. The two disagree at
the seams: at 380 nm Smith & Baker's 0.0220 is about twice Pope & Fry's 0.01137 (Pope & Fry,
p. 8720, find "significant disagreement below 490 nm" and attribute it to purity and
scattering in the earlier, natural-water-derived values); between 370 and 380 nm the curve is
the straight line from Smith & Baker's 370 nm row to Pope & Fry's 380 nm row. At 727.5-730 nm
it joins Pope & Fry's 1.678 to Smith & Baker's 1.799. Salts barely change absorption in the
visible (Pegau, Gray and Zaneveld, "Absorption and attenuation of visible and near-infrared
light in water: dependence on temperature and salinity", Appl. Opt. 36(24), 6035-6046, 1997,
find the salinity effect strong only in the near infrared), so pure-water absorption is used
for pure sea water.

Pure seawater scattering (``pure_seawater_scattering_per_m``, any wavelength, used 300-800):

    b_w(lambda) = 0.00288 (lambda / 500)^-4.32   (1/m)

A. Morel, "Optical properties of pure water and pure sea water", in Jerlov and Steemann
Nielsen (eds.), "Optical Aspects of Oceanography", Academic Press 1974, pp. 1-24 (sea water of
salinity 35-38, the value at 500 nm 30 % above pure water's 0.00222). Monotonically decreasing.

Natural water (the presets, valid ``PRESET_RANGE_NM`` = 400-700 nm, the range of Bricaud et
al.'s table): a bio-optical model with the structure of C. D. Mobley's "Classic Case 1 IOP
model" (Ocean Optics Web Book, "A Classic IOP Model for Case 1 Water", updated 13 March 2021,
oceanopticsbook.info; Mobley, "Light and Water", Academic Press 1994, eqs. 3.27 and 3.40;
after Prieur and Sathyendranath 1981 and Gordon and Morel 1983):

    a(lambda) = a_w(lambda) + a_ph(lambda) + a_g(lambda)
    a_ph(lambda) = A(lambda) C^(1 - B(lambda))                 (Bricaud et al. 1995, Table 2)
    a_g(lambda) = 0.2 a_ph(440) exp(-S (lambda - 440)),  S = 0.014 /nm
    b(lambda) = b_w(lambda) + b_p(530) (530 / lambda)^n,  n = 1
    b_b(lambda) = 0.5 b_w(lambda) + 0.0183 b_p(lambda)
    K_d(lambda) = (1 + 0.005 theta_s) a + 4.18 (1 - 0.52 exp(-10.8 a)) b_b,  theta_s = 0

- a_ph: phytoplankton absorption for a chlorophyll concentration C (mg m^-3), a*_ph = A C^-B
  (Bricaud, Babin, Morel and Claustre 1995, J. Geophys. Res. 100(C7), 13321-13332, Table 2, in
  place of the Classic model's Prieur-Sathyendranath shape, whose numbers were not found).
- a_g: coloured dissolved organic matter (CDOM) covarying with particle absorption, 20 % of
  it at 440 nm (the Classic Case 1 model's eq. 3, "an average of many measurements"), with the
  exponential slope S = 0.014 nm^-1 of Bricaud, Morel and Prieur, "Absorption by dissolved
  organic matter of the sea (yellow substance) in the UV and visible domains", Limnol.
  Oceanogr. 26(1), 43-53 (1981).
- b_p: particle scattering falling as 1/lambda (n = 1): Gordon and Morel (1983) as used in
  the Classic Case 1 model and Morel and Maritorena, "Bio-optical properties of oceanic
  waters: a reappraisal", J. Geophys. Res. 106(C4), 7163-7180 (2001), whose oceanic
  b_p(660) = 0.347 C^0.766 (Scripps' LS2 code, bp_from_Chla.m) ties it to C in Case 1 water.
- b_b: backscattering, half of pure sea water's scattering and 1.83 % of the particles',
  the ratio of Petzold's average-particle phase function (Mobley, Gentili, Gordon et al.,
  "Comparison of numerical models for computing underwater light fields", Appl. Opt. 32(36),
  7484-7504, 1993; Mobley 1994): the presets are Petzold's waters.
- K_d: the diffuse attenuation of downwelling irradiance, the sunlight's, from a and b_b by
  Z. Lee, K. Du and R. Arnone, "A model for the diffuse attenuation coefficient of downwelling
  irradiance", J. Geophys. Res. 110, C02017 (2005), eq. 11 (the mean over the layer above the
  10 % light depth, within about 2 % of Hydrolight; as coded in belasi01/HyperocR,
  Kd.Lee2005), with the sun overhead (``SUN_ZENITH_DEG``; 1.24 a at the 48.2 deg of the ASTM
  G173 spectrum's air mass 1.5). One water gives both the beam's c and the sunlight's K_d.

One number per preset is published, c at 530 nm, and each preset's constituents are fitted to
it (``PRESET_FIT``, ``fitted_constituents``; tests/test_seawater.py pins them):

- "case1" (pure_sea, clear_ocean: the oceanic waters): the one-parameter Case 1 water of
  chlorophyll C, b_p of Morel and Maritorena (2001), C by bisection so that c(530) is the
  published a + b. Its a and b at 530 nm are the model's, not Petzold's split: Petzold's
  a = c - b for AUTEC 8 (0.114 /m, 2.6 times pure water's 0.0434) would need C = 7 mg m^-3 of
  chlorophyll-equivalent absorber and give a K_d of at least 0.114 /m, against Jerlov's (1976)
  oceanic type IB's 0.058 /m at 530 nm; the Case 1 fit gives 0.055 /m.
- "iops" (coastal, turbid_harbor): C from a(530) = a_preset and b_p(530) = b_preset - b_w(530)
  (two parameters, Petzold's a and b both kept); the coastal K_d(520) this gives, 0.2047 /m,
  is Jerlov's coastal type 3 (0.204) to 0.4 %.

| preset | fit | a, b at 530 nm | C (mg m^-3) | a_g(440) | b_p(530) | c 450/530 | K_d 450/530 |
|---|---|---|---|---|---|---|---|
| pure_sea | case1 | 0.0437, 0.0123 | 0.00742 | 0.00031 | 0.0101 | 0.491 | 0.353 (Jerlov I 0.40) |
| clear_ocean | case1 | 0.0464, 0.1046 | 0.153 | 0.0023 | 0.1024 | 0.977 | 0.608 (IB 0.625) |
| coastal | iops | 0.179, 0.219 | 15.2 | 0.0495 | 0.2168 | 1.317 | 1.472 (3: 1.97) |
| turbid_harbor | iops | 0.295, 1.875 | 31.6 | 0.0809 | 1.8728 | 1.212 | 1.355 (9: 2.13) |

c and K_d move the same way from 530 to 450 nm in every preset, as the Jerlov type nearest
each does. K_d(520) against Jerlov's: pure_sea 0.0452 (I 0.0398), clear_ocean 0.0537 (IB
0.0516), coastal 0.2047 (3 0.204), turbid_harbor 0.445 (9 0.822: Petzold's harbour water,
a(530) = 0.295, absorbs less than Jerlov's most turbid type). Below 450 nm the model's oceanic
K_d stays under Jerlov's (Pope & Fry's pure water absorbs less in the blue than the older
values behind Jerlov's tables) and its coastal K_d under type 3's (less CDOM).

A scenario's explicit c (``water.attenuation_per_m``) is a water of the preset's kind with
every constituent scaled by one factor, k = (c - c_sw) / (c_p - c_sw) at the wavelength (c_sw
pure sea water's a_w + b_w, c_p the preset's), so the sunlight follows the user's water
(``diffuse_attenuation_per_m``); a c at or below pure sea water's gives pure sea water's K_d.
``water.diffuse_attenuation_per_m`` sets K_d itself.

Read C as a chlorophyll-equivalent absorber, not a measurement: a single number at 530 nm
cannot separate phytoplankton from detritus or CDOM. pure_sea's C = 0.0074 is below the
0.02-25 mg m^-3 that Bricaud et al.'s table was fitted to (its water is almost pure sea
water). For a real water body set the constituents yourself (``WaterModel``).
The turbid_harbor preset (0.295, 1.875; Zeng et al. 2017 Table II and Kaushal and Kaddoum
2016) differs from Petzold's own harbour stations (NUC 2040: a = 0.366, b = 1.824 at 530 nm);
the preset's numbers are reproduced, as the simulator uses them; c = 2.17 /m where Mobley's
"Light and Water" (1994, Table 3.10) prints 2.19 (``water.py``).

Refractive index of seawater (``refractive_index``): X. Quan and E. S. Fry, "Empirical
equation for the index of refraction of seawater", Appl. Opt. 34(18), 3477-3480 (1995),
eq. (3) with n0-n9 as printed (p. 3479; transcribed in tishibashi-cpu/jerlov,
jerlov/refraction.py), valid 400-700 nm, salinity 0-35, 0-30 C.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np

from uwoc_mj.optics import spectra
from uwoc_mj.optics._checks import scalar_or_array

#: The presets' reference wavelength (nm): Petzold's (1972) 530 nm (module docstring).
REFERENCE_WAVELENGTH_NM = 530.0
#: Range of the pure-water functions (nm): Smith & Baker 300-370, Pope & Fry 380-727.5,
#: Smith & Baker 730-800.
PURE_WATER_RANGE_NM = (300.0, 800.0)
#: Range of the natural-water model (nm): Bricaud et al.'s (1995) Table 2.
PRESET_RANGE_NM = (400.0, 700.0)
#: Morel (1974): pure seawater scattering at 500 nm (1/m) and its wavelength exponent.
MOREL_BW500_PER_M = 0.00288
MOREL_BW_EXPONENT = 4.32
#: Classic Case 1 IOP model (Mobley, Ocean Optics Web Book, 2021, eq. 3): CDOM absorption at
#: 440 nm as a fraction of particle absorption at 440 nm.
CDOM_FRACTION_440 = 0.2
#: Bricaud, Morel and Prieur (1981): mean exponential slope of CDOM absorption (1/nm).
CDOM_SLOPE_PER_NM = 0.014
#: Particle-scattering wavelength exponent: b_p ~ lambda^-1 (Gordon and Morel 1983; Morel and
#: Maritorena 2001).
PARTICLE_SCATTERING_EXPONENT = 1.0
#: Morel and Maritorena (2001): b_p(660) = 0.347 C^0.766 (1/m), b_p ~ 1/lambda (Scripps' LS2
#: code, bp_from_Chla.m): the oceanic presets' particle scattering.
MM2001_BP660_PER_M = 0.347
MM2001_BP_CHL_EXPONENT = 0.766
#: Backscattering ratios: pure sea water 0.5 (Rayleigh-like, Morel 1974); particles 0.0183,
#: Petzold's average-particle phase function (Mobley, Gentili, Gordon et al., Appl. Opt. 32(36),
#: 7484-7504, 1993; Mobley, "Light and Water", 1994).
WATER_BACKSCATTER_RATIO = 0.5
PARTICLE_BACKSCATTER_RATIO = 0.0183
#: Lee, Du and Arnone (2005), J. Geophys. Res. 110, C02017, eq. 11:
#: K_d = (1 + m0 theta_s) a + m1 (1 - m2 exp(-m3 a)) b_b, theta_s the sun's zenith (deg).
LEE2005_KD = (0.005, 4.18, 0.52, 10.8)
#: The sun's zenith angle for K_d (deg): overhead, the least K_d and the most sunlight, as the
#: background model's other upper bounds (``background.py``).
SUN_ZENITH_DEG = 0.0
#: How each preset's constituents are found (module docstring): "case1" fits C of the oceanic
#: Case 1 water to the published c at 530 nm; "iops" fits C and b_p to the published a and b.
PRESET_FIT = {"pure_sea": "case1", "clear_ocean": "case1", "coastal": "iops",
              "turbid_harbor": "iops"}
#: Published a and b (1/m) at about 520-530 nm of the simulator's presets (``water.py``:
#: Petzold 1972 as tabulated by Zeng et al. 2017 Table II and Kaushal & Kaddoum 2016).
PRESET_IOPS = {
    "pure_sea": (0.053, 0.003),
    "clear_ocean": (0.114, 0.037),
    "coastal": (0.179, 0.219),
    "turbid_harbor": (0.295, 1.875),
}
#: Quan & Fry (1995) eq. (3) coefficients n0..n9 (p. 3479).
_QUAN_FRY_1995 = (1.31405, 1.779e-4, -1.05e-6, 1.6e-8, -2.02e-6,
                  15.868, 0.01155, -0.00423, -4382.0, 1.1455e6)

#: Pure-water absorption rows (nm, 1/m): Smith & Baker below 380 and above 727.5 nm.
_SB = spectra.SMITH_BAKER_1981
_PURE_WATER = np.vstack((_SB[(_SB[:, 0] >= 300.0) & (_SB[:, 0] < 380.0)],
                         spectra.POPE_FRY_1997,
                         _SB[(_SB[:, 0] > 727.5) & (_SB[:, 0] <= 800.0)]))
_PURE_WATER.flags.writeable = False


def _check_range(wavelength_nm: Any, bounds: tuple[float, float], what: str) -> np.ndarray:
    wl = np.asarray(wavelength_nm, dtype=float)
    lo, hi = bounds
    if wl.ndim == 0:
        inside = lo <= float(wl) <= hi  # False for NaN
    else:
        inside = bool(wl.size == 0 or (wl.min() >= lo and wl.max() <= hi))
    if not inside:
        raise ValueError(f"{what} is valid for {lo:g}-{hi:g} nm; got {wavelength_nm!r} nm")
    return wl


def pure_water_absorption_per_m(wavelength_nm: Any) -> Any:
    """a_w (1/m), 300-800 nm: Pope & Fry (1997) 380-727.5 nm, Smith & Baker (1981) outside."""
    wl = _check_range(wavelength_nm, PURE_WATER_RANGE_NM, "pure-water absorption")
    return scalar_or_array(np.interp(wl, _PURE_WATER[:, 0], _PURE_WATER[:, 1]))


def pure_seawater_scattering_per_m(wavelength_nm: Any) -> Any:
    """b_w = 0.00288 (lambda/500)^-4.32 (1/m), Morel (1974); 300-800 nm accepted."""
    wl = _check_range(wavelength_nm, PURE_WATER_RANGE_NM, "pure-seawater scattering")
    return scalar_or_array(MOREL_BW500_PER_M * (wl / 500.0) ** -MOREL_BW_EXPONENT)


def phytoplankton_absorption_per_m(wavelength_nm: Any, chlorophyll_mg_m3: float) -> Any:
    """a_ph = A(lambda) C^(1 - B(lambda)) (1/m), Bricaud et al. (1995) Table 2, 400-700 nm."""
    if not (math.isfinite(chlorophyll_mg_m3) and chlorophyll_mg_m3 >= 0.0):
        raise ValueError(f"chlorophyll_mg_m3 must be >= 0, got {chlorophyll_mg_m3!r}")
    wl = _check_range(wavelength_nm, PRESET_RANGE_NM, "phytoplankton absorption")
    if chlorophyll_mg_m3 == 0.0:
        return scalar_or_array(np.zeros_like(wl))
    a_coef = spectra.interpolate(spectra.BRICAUD_1995, wl, 1, "Bricaud et al. (1995)")
    b_coef = spectra.interpolate(spectra.BRICAUD_1995, wl, 2, "Bricaud et al. (1995)")
    return scalar_or_array(np.asarray(a_coef) * chlorophyll_mg_m3 ** (1.0 - np.asarray(b_coef)))


@dataclass(frozen=True)
class WaterModel:
    """A natural water's constituents; ``absorption_per_m`` etc. give its spectra (400-700 nm).

    - chlorophyll_mg_m3: C of the Bricaud et al. (1995) phytoplankton term;
    - cdom_440_per_m: a_g(440) (1/m); None (default) ties it to the Classic Case 1 rule,
      0.2 a_ph(440);
    - particle_scattering_per_m: b_p at ``reference_nm`` (1/m);
    - particle_exponent: n of b_p ~ lambda^-n (default 1).
    """

    chlorophyll_mg_m3: float
    particle_scattering_per_m: float
    cdom_440_per_m: float | None = None
    particle_exponent: float = PARTICLE_SCATTERING_EXPONENT
    reference_nm: float = REFERENCE_WAVELENGTH_NM

    def __post_init__(self) -> None:
        for name in ("chlorophyll_mg_m3", "particle_scattering_per_m", "particle_exponent"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be finite and >= 0, got {value!r}")
        if self.cdom_440_per_m is not None and not (
                math.isfinite(self.cdom_440_per_m) and self.cdom_440_per_m >= 0.0):
            raise ValueError(f"cdom_440_per_m must be >= 0, got {self.cdom_440_per_m!r}")
        _check_range(self.reference_nm, PRESET_RANGE_NM, "reference_nm")

    @property
    def cdom_at_440_per_m(self) -> float:
        """a_g(440) (1/m): as given, or 0.2 a_ph(440)."""
        if self.cdom_440_per_m is not None:
            return self.cdom_440_per_m
        return CDOM_FRACTION_440 * phytoplankton_absorption_per_m(440.0, self.chlorophyll_mg_m3)

    def cdom_absorption_per_m(self, wavelength_nm: Any) -> Any:
        """a_g = a_g(440) exp(-0.014 (lambda - 440)) (1/m)."""
        wl = _check_range(wavelength_nm, PRESET_RANGE_NM, "CDOM absorption")
        return scalar_or_array(self.cdom_at_440_per_m * np.exp(-CDOM_SLOPE_PER_NM * (wl - 440.0)))

    def absorption_per_m(self, wavelength_nm: Any) -> Any:
        """a = a_w + a_ph + a_g (1/m), 400-700 nm."""
        wl = _check_range(wavelength_nm, PRESET_RANGE_NM, "the natural-water model")
        a_ph = phytoplankton_absorption_per_m(wl, self.chlorophyll_mg_m3)
        return scalar_or_array(np.asarray(pure_water_absorption_per_m(wl)) + np.asarray(a_ph)
                               + np.asarray(self.cdom_absorption_per_m(wl)))

    def scattering_per_m(self, wavelength_nm: Any) -> Any:
        """b = b_w + b_p(ref) (ref / lambda)^n (1/m), 400-700 nm."""
        wl = _check_range(wavelength_nm, PRESET_RANGE_NM, "the natural-water model")
        return scalar_or_array(np.asarray(pure_seawater_scattering_per_m(wl))
                               + self.particle_scattering_per_m
                               * (self.reference_nm / wl) ** self.particle_exponent)

    def attenuation_per_m(self, wavelength_nm: Any) -> Any:
        """c = a + b (1/m), 400-700 nm: the e^{-cd} of the line of sight."""
        return scalar_or_array(np.asarray(self.absorption_per_m(wavelength_nm))
                               + np.asarray(self.scattering_per_m(wavelength_nm)))

    def backscattering_per_m(self, wavelength_nm: Any) -> Any:
        """b_b = 0.5 b_w + 0.0183 b_p (1/m), 400-700 nm (``*_BACKSCATTER_RATIO``)."""
        wl = _check_range(wavelength_nm, PRESET_RANGE_NM, "the natural-water model")
        b_w = np.asarray(pure_seawater_scattering_per_m(wl))
        b_p = np.asarray(self.scattering_per_m(wl)) - b_w
        return scalar_or_array(WATER_BACKSCATTER_RATIO * b_w + PARTICLE_BACKSCATTER_RATIO * b_p)

    def diffuse_attenuation_per_m(self, wavelength_nm: Any,
                                  sun_zenith_deg: float = SUN_ZENITH_DEG) -> Any:
        """K_d (1/m) of downwelling irradiance from this water's a and b_b, Lee et al. (2005)
        eq. 11 (``lee2005_kd_per_m``), 400-700 nm: the sunlight's attenuation with depth."""
        return lee2005_kd_per_m(self.absorption_per_m(wavelength_nm),
                                self.backscattering_per_m(wavelength_nm), sun_zenith_deg)


def lee2005_kd_per_m(absorption_per_m: Any, backscattering_per_m: Any,
                     sun_zenith_deg: float = SUN_ZENITH_DEG) -> Any:
    """K_d = (1 + 0.005 theta_s) a + 4.18 (1 - 0.52 exp(-10.8 a)) b_b (1/m): Lee, Du and
    Arnone (2005) eq. 11, the mean K_d of the layer above the 10 % light depth, fitted to
    Hydrolight runs (about 2 % mean error); a, b_b in 1/m, theta_s the sun's zenith in air (deg).
    """
    if not 0.0 <= sun_zenith_deg < 90.0:
        raise ValueError(f"sun_zenith_deg must be in [0, 90), got {sun_zenith_deg!r}")
    m0, m1, m2, m3 = LEE2005_KD
    a = np.asarray(absorption_per_m, dtype=float)
    b_b = np.asarray(backscattering_per_m, dtype=float)
    return scalar_or_array((1.0 + m0 * sun_zenith_deg) * a
                           + m1 * (1.0 - m2 * np.exp(-m3 * a)) * b_b)


def case1_particle_scattering_per_m(chlorophyll_mg_m3: float,
                                    wavelength_nm: float = REFERENCE_WAVELENGTH_NM) -> float:
    """b_p = 0.347 C^0.766 (660 / lambda) (1/m): Morel and Maritorena (2001), oceanic Case 1."""
    return (MM2001_BP660_PER_M * chlorophyll_mg_m3 ** MM2001_BP_CHL_EXPONENT
            * 660.0 / wavelength_nm)


def case1_water(chlorophyll_mg_m3: float) -> WaterModel:
    """The oceanic Case 1 water of chlorophyll C (mg m^-3): Bricaud et al. (1995) phytoplankton,
    CDOM 0.2 a_ph(440), particle scattering of Morel and Maritorena (2001) (module docstring)."""
    return WaterModel(chlorophyll_mg_m3, case1_particle_scattering_per_m(chlorophyll_mg_m3))


def _check_preset(preset: str) -> tuple[float, float]:
    try:
        return PRESET_IOPS[preset]
    except (KeyError, TypeError):
        raise ValueError(f"water preset must be one of {tuple(PRESET_IOPS)}, "
                         f"got {preset!r}") from None


def _bisect_log(excess, lo: float = 1e-9, hi: float = 1e4) -> float:
    """The root of ``excess``, increasing in x, by bisection in log x (scipy.optimize would
    cost every run its import time, docs/performance.md; tests/test_seawater.py checks it by
    brentq)."""
    lo, hi = math.log(lo), math.log(hi)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if excess(math.exp(mid)) > 0.0:
            hi = mid
        else:
            lo = mid
        if hi - lo < 1e-15:
            break
    return math.exp(0.5 * (lo + hi))


@cache
def fitted_constituents(preset: str) -> WaterModel:
    """The ``WaterModel`` of a preset (``PRESET_FIT``): for "case1", the Case 1 water whose c at
    530 nm is the published a + b; for "iops", C and b_p(530) fitted to the published a and b."""
    a_ref, b_ref = _check_preset(preset)
    lam = REFERENCE_WAVELENGTH_NM
    a_w = pure_water_absorption_per_m(lam)
    b_w = pure_seawater_scattering_per_m(lam)
    if PRESET_FIT[preset] == "case1":
        c_ref = a_ref + b_ref
        if c_ref <= a_w + b_w:
            raise ValueError(f"preset {preset!r} is below pure seawater at {lam:g} nm")
        # c(530) grows monotonically with C (every term does).
        return case1_water(_bisect_log(
            lambda chl: case1_water(chl).attenuation_per_m(lam) - c_ref))
    b_p = b_ref - b_w
    if a_ref <= a_w or b_p < 0.0:
        raise ValueError(f"preset {preset!r} is below pure seawater at {lam:g} nm")
    # a(530) grows monotonically with C.
    chl = _bisect_log(lambda chl: WaterModel(chl, b_p).absorption_per_m(lam) - a_ref)
    return WaterModel(chl, float(b_p))


def absorption_per_m(preset: str, wavelength_nm: Any) -> Any:
    """a(lambda) (1/m) of a ``water.py`` preset, 400-700 nm (``fitted_constituents``)."""
    return fitted_constituents(preset).absorption_per_m(wavelength_nm)


def scattering_per_m(preset: str, wavelength_nm: Any) -> Any:
    """b(lambda) (1/m) of a ``water.py`` preset, 400-700 nm (``fitted_constituents``)."""
    return fitted_constituents(preset).scattering_per_m(wavelength_nm)


def attenuation_per_m(preset: str, wavelength_nm: Any) -> Any:
    """c(lambda) = a + b (1/m) of a ``water.py`` preset, 400-700 nm (ValueError outside);
    exactly the published c at 530 nm."""
    return fitted_constituents(preset).attenuation_per_m(wavelength_nm)


def backscattering_per_m(preset: str, wavelength_nm: Any) -> Any:
    """b_b(lambda) (1/m) of a ``water.py`` preset, 400-700 nm."""
    return fitted_constituents(preset).backscattering_per_m(wavelength_nm)


def diffuse_attenuation_per_m(preset: str, wavelength_nm: float,
                              attenuation_per_m: float | None = None,
                              sun_zenith_deg: float = SUN_ZENITH_DEG) -> float:
    """K_d (1/m) of the sunlight in a preset's water, or in the water of beam attenuation
    ``attenuation_per_m`` (the user's c at ``wavelength_nm``), 400-700 nm.

    The user's water is the preset's with every constituent scaled by one factor k, so that its
    c at the wavelength is the given one: a = a_w + k (a_p - a_w), b_b = b_bw + k (b_bp - b_bw)
    with k = (c - c_sw) / (c_p - c_sw), c_sw = a_w + b_w pure sea water's (module docstring);
    k = 1 is the preset itself, and a c at or below pure sea water's (k <= 0) is pure sea water.
    K_d from a and b_b by Lee et al. (2005) eq. 11.
    """
    model = fitted_constituents(preset)
    a_p = float(model.absorption_per_m(wavelength_nm))
    bb_p = float(model.backscattering_per_m(wavelength_nm))
    if attenuation_per_m is not None:
        if not (math.isfinite(attenuation_per_m) and attenuation_per_m >= 0.0):
            raise ValueError(f"attenuation_per_m must be >= 0, got {attenuation_per_m!r}")
        a_w = pure_water_absorption_per_m(wavelength_nm)
        b_w = pure_seawater_scattering_per_m(wavelength_nm)
        c_sw = a_w + b_w
        k = max(0.0, (attenuation_per_m - c_sw)
                / (float(model.attenuation_per_m(wavelength_nm)) - c_sw))
        if k != 1.0:
            bb_w = WATER_BACKSCATTER_RATIO * b_w
            a_p, bb_p = a_w + k * (a_p - a_w), bb_w + k * (bb_p - bb_w)
    return float(lee2005_kd_per_m(a_p, bb_p, sun_zenith_deg))


def refractive_index(wavelength_nm: Any, salinity_psu: float = 35.0,
                     temperature_c: float = 20.0) -> Any:
    """Seawater's refractive index, Quan & Fry (1995) eq. (3); 400-700 nm, S 0-35, T 0-30 C.

    n = n0 + (n1 + n2 T + n3 T^2) S + n4 T^2 + (n5 + n6 S + n7 T)/l + n8/l^2 + n9/l^3, l in nm.
    """
    wl = _check_range(wavelength_nm, PRESET_RANGE_NM, "Quan & Fry's equation")
    if not 0.0 <= salinity_psu <= 35.0:
        raise ValueError(f"salinity_psu must be in [0, 35], got {salinity_psu!r}")
    if not 0.0 <= temperature_c <= 30.0:
        raise ValueError(f"temperature_c must be in [0, 30], got {temperature_c!r}")
    n0, n1, n2, n3, n4, n5, n6, n7, n8, n9 = _QUAN_FRY_1995
    s, t = salinity_psu, temperature_c
    n = (n0 + (n1 + n2 * t + n3 * t * t) * s + n4 * t * t
         + (n5 + n6 * s + n7 * t) / wl + n8 / wl ** 2 + n9 / wl ** 3)
    return scalar_or_array(n)


#: Jerlov's (1976) water types as users write them (oceanic I-III, coastal 1-9), by the
#: name of the row in ``spectra.JERLOV_1976_KD``: "III", "type 3C", "Jerlov II", "1c".
_JERLOV_OCEANIC = ("I", "IA", "IB", "II", "III")
_JERLOV_COASTAL = ("1", "3", "5", "7", "9")
#: The wavelength of the preset's and the type's K_d in :func:`jerlov_hint` (nm): a printed
#: row of Jerlov's table, nearest the presets' 530 nm.
JERLOV_HINT_NM = 525.0


def jerlov_types(written: str) -> list[str]:
    """The Jerlov types (rows of ``spectra.JERLOV_1976_KD``) a ``water.preset`` value may
    mean: an oceanic roman numeral ("III"), a coastal number ("3", "3C"), with or without
    "Jerlov" and "type"; a bare "1" or "3" is both the coastal type and the oceanic one its
    roman numeral names ("3": coastal 3 or oceanic III). [] for anything else."""
    word = written.strip().upper()
    for noise in ("JERLOV", "TYPE", "OCEANIC", "COASTAL", " ", "-", "_"):
        word = word.replace(noise, "")
    if word in _JERLOV_OCEANIC:
        return [word]
    if word.endswith("C") and word[:-1] in _JERLOV_COASTAL:
        return [word[:-1]]
    roman = {"1": "I", "2": "II", "3": "III"}.get(word)
    return [t for t in ((word if word in _JERLOV_COASTAL else None), roman) if t]


def jerlov_hint(written: str) -> str:
    """For a ``water.preset`` value that names a Jerlov type (:func:`jerlov_types`), what it
    means here: each type's K_d at :data:`JERLOV_HINT_NM` (Jerlov 1976, Table XXVII) beside the
    preset whose own K_d is nearest (in ratio), and the keys that give the water's own
    numbers; "" for anything else. The presets are Petzold's measured waters, not Jerlov's
    classes (docs/optics.md), so a type is not read as one."""
    types = jerlov_types(written)
    if not types:
        return ""
    presets = {p: diffuse_attenuation_per_m(p, JERLOV_HINT_NM) for p in PRESET_IOPS}
    parts = []
    for t in types:
        kd = float(np.interp(JERLOV_HINT_NM, *spectra.JERLOV_1976_KD[t].T))
        nearest = min(presets, key=lambda p: abs(math.log(presets[p] / kd)))
        name = f"oceanic type {t}" if t in _JERLOV_OCEANIC else f"coastal type {t}C"
        parts.append(f"Jerlov's {name} has K_d {kd:.3g} /m at {JERLOV_HINT_NM:g} nm, "
                     f"nearest {nearest!r} ({presets[nearest]:.3g} /m)")
    return ("; a Jerlov type is not a preset (the presets are measured waters, "
            f"docs/optics.md): {' and '.join(parts)}; write that preset, or give your water's "
            "own numbers as water.attenuation_per_m (the beam's c) and "
            "water.diffuse_attenuation_per_m (the sunlight's K_d)")
