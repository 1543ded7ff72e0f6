"""Photodetectors as on their data sheets: the parts, the detector kinds (PIN, APD), the ideal
concentrator in water and the optical band-pass filter in front of them.

Pure numpy (no MuJoCo); SI units (A, W, Hz, ohm, K, m^2), wavelengths in nm.

The detector family, :data:`DETECTORS` (``[receiver.detector] kind``): ``"pin"`` (default, a
Hamamatsu S1223-01) and ``"apd"`` (a Hamamatsu S12023-10), each a class with its own
``Config`` built as ``cls(config)``. A detector gives its responsivity at a wavelength (from
its part's curve unless ``responsivity_a_w`` is given), its gain M and excess noise factor F,
its primary dark current, load and temperature; the noise is
``photodetector.noise_terms_a2``'s, the package's one formula (shot noise multiplied by
M^2 F for an APD; G. Keiser, "Optical Fiber Communications", 4th ed., McGraw-Hill 2011,
ch. 6; G. P. Agrawal, "Fiber-Optic Communication Systems", 4th ed., Wiley 2010, Sec. 4.4;
S. D. Personick, Proc. IEEE 65(12), 1670-1678, 1977). The excess noise factor is either the
data-sheet power law F = M^x
(``excess_noise_factor(M, x=...)``) or McIntyre's
F = k M + (1 - k)(2 - 1/M) for an ionisation-coefficient ratio k (R. J. McIntyre,
"Multiplication noise in uniform avalanche diodes", IEEE Trans. Electron Devices ED-13(1),
164-168, 1966, doi:10.1109/T-ED.1966.15651; silicon k = 0.02-0.05, Agrawal 2010 Table 4.2).

Responsivity from quantum efficiency: R = eta q lambda / (h c) (A/W), q, h, c the exact SI
2019 values; ``responsivity_from_qe`` and its inverse ``qe_from_responsivity``.

Ideal non-imaging concentrator immersed in water. Etendue (the product n^2 A Omega_proj of a
beam, with Omega_proj = pi sin^2(theta) for a cone of half-angle theta) is conserved by any
lossless optical system (W. T. Welford and R. Winston, "High Collection Nonimaging Optics",
Academic Press 1989, Appendix A). Light entering an aperture A_in from the outer medium of
index n_o within a half-angle Psi carries n_o^2 A_in pi sin^2(Psi); at the exit, in the
concentrator's index n_c, it can spread over at most a hemisphere, n_c^2 A_out pi sin^2(90
deg). Conservation bounds the concentration A_in / A_out:

    g = A_in / A_out <= (n_c / n_o)^2 / sin^2(Psi)

Equality is the ideal concentrator (``concentrator_gain``). In air (n_o = 1) it is Kahn and
Barry's eq. 8, g = n^2 / sin^2(Psi_c) (Proc. IEEE 85(2), 1997); with the entrance in water
(n_o ~ 1.33-1.34) the water's index divides, as stated for concentrators whose entrance and
exit apertures are immersed in media of indices n1, n2: C_max = n2^2 / (n1^2 sin^2 theta_a)
(X. Ning, R. Winston and J. O'Gallagher, "Dielectric totally internally reflecting
concentrators", Appl. Opt. 26(2), 300-305, 1987, eq. 1). At n_c = 1.5, Psi = 30 deg:
9.0 in air, (1.5/1.333)^2 / 0.25 = 5.06 in water (2.5 dB less). Outside the field of view
g = 0.

Band-pass filter (``BandPassFilter``): an ideal rectangular pass band of full width
``bandwidth_nm`` around ``center_nm`` with in-band transmittance T: the signal's power is
multiplied by T when its wavelength is in the band (0 outside), and a broadband background's
by T over the band's width (``background.py`` takes the width).

Parts (``PARTS``; every number's source in its ``sources`` field):

- ``S1223_01``: Hamamatsu S1223-01 Si PIN (the simulator's default detector; as
  ``photodetector.Photodetector``'s defaults): typical photosensitivity curve from
  ``spectra.S1223_01_RESPONSIVITY`` (400-1000 nm; data sheet KPIN1050E02), (3.6 mm)^2, dark
  current 0.1 nA and 20 pF at V_R = 20 V (secondary, docs/photodetector.md).
- ``S12023_10``: Hamamatsu S12023-10 Si APD (near-infrared type, 1.0 mm diameter): 0.5 A/W at
  800 nm and M = 1, usable gain to M = 100, dark current 0.2 nA at M = 100, 6 pF, F = M^0.3
  (data sheet KAPD1007E19, as transcribed in a public LED-link design note in the code index,
  labelled "DATASHEET (KAPD1007E19)"; secondary). Its 625, 765 and 850 nm responsivities
  (0.30, 0.47, 0.48 A/W) are that note's readings of the data sheet's QE curve scaled to the
  800 nm value ("GRAPH-READ + DERIVED"). No value below 625 nm was found: at blue-green
  wavelengths give ``responsivity_a_w`` yourself.
- ``C30902EH``: Excelitas C30902EH Si reach-through APD (0.5 mm): recommended gain M = 150
  (data sheet Rev. 2022.02, p. 3, Table 4), k_eff = 0.02 (ibid., Note 3), 77 A/W at 830 nm at
  M = 150, i.e. 0.513 A/W at M = 1 (derived), dark current 15 nA at M = 150, 1.6 pF (the
  same design note; the gain and k_eff also quoted, with the page, by a public physics
  calculator's reference notes). Responsivity known at 830 nm only.

An APD's data sheet gives the total dark current I_D at one gain. With I_D = I_ds + M I_db and
no split given, it is all taken as the multiplied bulk term, I_db = I_D / M (an assumption;
pessimistic, since any surface part is in fact not multiplied).

The APD's responsivity at unit gain below 625 nm is not on any source found for the
S12023-10: by default it is silicon's spectral shape, the S1223-01's curve, scaled to the
S12023-10's 0.50 A/W at 800 nm (an assumption, said in the key's doc; give
``responsivity_a_w`` from your part's data sheet).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from uwoc_mj.config import Registry, param
from uwoc_mj.optics import spectra
from uwoc_mj.optics._checks import check_non_negative, check_positive, scalar_or_array
from uwoc_mj.optics.photodetector import ELEMENTARY_CHARGE_C, LIGHT_SPEED_M_S, PLANCK_J_S


def responsivity_from_qe(quantum_efficiency: Any, wavelength_nm: Any) -> Any:
    """R = eta q lambda / (h c) (A/W) for external quantum efficiency eta in [0, 1]."""
    eta = np.asarray(quantum_efficiency, dtype=float)
    wl = np.asarray(wavelength_nm, dtype=float)
    if np.any(eta < 0.0) or np.any(eta > 1.0):
        raise ValueError("quantum_efficiency must be in [0, 1]")
    if np.any(wl <= 0.0):
        raise ValueError("wavelength_nm must be > 0")
    return scalar_or_array(eta * ELEMENTARY_CHARGE_C * wl * 1e-9 / (PLANCK_J_S * LIGHT_SPEED_M_S))


def qe_from_responsivity(responsivity_a_w: Any, wavelength_nm: Any) -> Any:
    """eta = R h c / (q lambda): the inverse of ``responsivity_from_qe``."""
    r = np.asarray(responsivity_a_w, dtype=float)
    wl = np.asarray(wavelength_nm, dtype=float)
    if np.any(wl <= 0.0):
        raise ValueError("wavelength_nm must be > 0")
    return scalar_or_array(r * PLANCK_J_S * LIGHT_SPEED_M_S / (ELEMENTARY_CHARGE_C * wl * 1e-9))


def excess_noise_factor(gain: float, *, x: float | None = None, k: float | None = None
                        ) -> float:
    """F(M): the data sheet's F = M^x, or McIntyre's F = k M + (1 - k)(2 - 1/M). 1 at M = 1.

    Give exactly one of ``x`` (excess noise index) or ``k`` (ionisation ratio, 0 to 1).
    """
    if not (math.isfinite(gain) and gain >= 1.0):
        raise ValueError(f"gain must be >= 1, got {gain!r}")
    if (x is None) == (k is None):
        raise ValueError("give exactly one of x (F = M^x) or k (McIntyre)")
    if x is not None:
        check_non_negative("x", x)
        return gain**x
    if not 0.0 <= k <= 1.0:
        raise ValueError(f"k must be in [0, 1], got {k!r}")
    return k * gain + (1.0 - k) * (2.0 - 1.0 / gain)


def concentrator_gain(concentrator_index: float, fov_half_angle_deg: float,
                      outer_index: float = 1.0, incidence_deg: float = 0.0) -> float:
    """Ideal concentrator gain (n_c / n_o)^2 / sin^2(Psi) inside the FOV, 0 outside.

    Both indices are absolute (against vacuum): ``concentrator_index`` n_c is the material's
    (e.g. 1.5 for glass), ``outer_index`` n_o the medium the light arrives in: 1 in air (Kahn
    and Barry 1997, eq. 8), about 1.33-1.34 in water (Ning, Winston and O'Gallagher 1987,
    eq. 1; the etendue derivation is in the module docstring; ``seawater.refractive_index``
    gives n_o).
    """
    check_positive("concentrator_index", concentrator_index)
    check_positive("outer_index", outer_index)
    if not 0.0 < fov_half_angle_deg <= 90.0:
        raise ValueError(f"fov_half_angle_deg must be in (0, 90], got {fov_half_angle_deg!r}")
    if not (math.isfinite(incidence_deg) and incidence_deg >= 0.0):
        raise ValueError(f"incidence_deg must be >= 0, got {incidence_deg!r}")
    if incidence_deg > fov_half_angle_deg:
        return 0.0
    return (concentrator_index / outer_index) ** 2 / math.sin(
        math.radians(fov_half_angle_deg)) ** 2


@dataclass(frozen=True)
class BandPassFilter:
    """An ideal rectangular optical band-pass filter: transmittance T over ``bandwidth_nm``."""

    center_nm: float
    bandwidth_nm: float
    transmittance: float

    def __post_init__(self) -> None:
        check_positive("center_nm", self.center_nm)
        check_positive("bandwidth_nm", self.bandwidth_nm)
        if not 0.0 < self.transmittance <= 1.0:
            raise ValueError(f"transmittance must be in (0, 1], got {self.transmittance!r}")

    def signal_transmittance(self, wavelength_nm: float) -> float:
        """T for a narrow-band signal inside the pass band, 0 outside it."""
        half = 0.5 * self.bandwidth_nm
        return self.transmittance if abs(wavelength_nm - self.center_nm) <= half else 0.0


@dataclass(frozen=True, eq=False)
class DetectorPart:
    """One photodetector part (SI). ``responsivity`` rows are (nm, A/W at M = 1).

    kind "pin" or "apd". For an APD, ``gain`` is the operating gain the ``dark_current_a`` was
    specified at, ``max_gain`` the usable limit, and exactly one of ``excess_noise_index`` (x)
    or ``ionization_ratio`` (k) gives F.
    """

    name: str
    kind: str
    responsivity: np.ndarray
    active_area_m2: float
    dark_current_a: float
    capacitance_f: float
    sources: str
    gain: float = 1.0
    max_gain: float = 1.0
    excess_noise_index: float | None = None
    ionization_ratio: float | None = None

    def __post_init__(self) -> None:
        if self.kind not in ("pin", "apd"):
            raise ValueError(f"kind must be 'pin' or 'apd', got {self.kind!r}")
        if self.kind == "apd" and (self.excess_noise_index is None) == (
                self.ionization_ratio is None):
            raise ValueError("an APD needs exactly one of excess_noise_index or ionization_ratio")
        table = np.array(self.responsivity, dtype=float)
        if table.ndim != 2 or table.shape[1] != 2 or np.any(np.diff(table[:, 0]) <= 0.0):
            raise ValueError("responsivity must be rows of (nm, A/W) with rising wavelengths")
        table.flags.writeable = False
        object.__setattr__(self, "responsivity", table)

    def responsivity_a_w(self, wavelength_nm: Any) -> Any:
        """R(lambda) at M = 1 (A/W), linear between the part's rows; ValueError outside them.

        A part with one row knows its responsivity at that wavelength only.
        """
        return spectra.interpolate(self.responsivity, wavelength_nm, 1,
                                   f"{self.name} responsivity")

    def excess_noise_factor(self, gain: float | None = None) -> float:
        """F at ``gain`` (default the part's operating gain); 1 for a PIN photodiode."""
        m = self.gain if gain is None else gain
        if self.kind == "pin":
            if m != 1.0:
                raise ValueError(f"{self.name} is a PIN photodiode: gain 1 only")
            return 1.0
        if not 1.0 <= m <= self.max_gain:
            raise ValueError(f"{self.name}: gain must be in [1, {self.max_gain:g}], got {m!r}")
        if self.excess_noise_index is not None:
            return excess_noise_factor(m, x=self.excess_noise_index)
        return excess_noise_factor(m, k=self.ionization_ratio)

    def dark_currents_a(self) -> tuple[float, float]:
        """(I_db, I_ds): the data sheet's total I_D at ``gain`` taken as all bulk, I_D / M."""
        return self.dark_current_a / self.gain, 0.0


#: The parts; module docstring for each one's sources.
PARTS: dict[str, DetectorPart] = {
    "S1223_01": DetectorPart(
        name="Hamamatsu S1223-01", kind="pin",
        responsivity=spectra.S1223_01_RESPONSIVITY[:, :2],
        active_area_m2=3.6e-3 * 3.6e-3, dark_current_a=1e-10, capacitance_f=20e-12,
        sources="Hamamatsu KPIN1050E02 (Feb. 2013); curve readings and dark current, "
                "capacitance secondary (docs/photodetector.md)"),
    "S12023_10": DetectorPart(
        name="Hamamatsu S12023-10", kind="apd",
        responsivity=np.array([[625.0, 0.30], [765.0, 0.47], [800.0, 0.50], [850.0, 0.48]]),
        active_area_m2=math.pi * 0.5e-3 ** 2, dark_current_a=0.2e-9, capacitance_f=6e-12,
        gain=100.0, max_gain=100.0, excess_noise_index=0.3,
        sources="Hamamatsu KAPD1007E19 via a public design note (secondary); 625/765/850 nm "
                "graph-read and scaled to the 800 nm table value"),
    "C30902EH": DetectorPart(
        name="Excelitas C30902EH", kind="apd",
        responsivity=np.array([[830.0, 77.0 / 150.0]]),
        active_area_m2=math.pi * 0.25e-3 ** 2, dark_current_a=15e-9, capacitance_f=1.6e-12,
        gain=150.0, max_gain=150.0, ionization_ratio=0.02,
        sources="Excelitas C30902EH data sheet Rev. 2022.02, p. 3, Table 4 and Note 3 (gain, "
                "k_eff); responsivity, dark current, capacitance via a public design note"),
}


# --------------------------------------------------------------------------- the kinds


DETECTORS = Registry("detector", doc="the photodetector: pin (Hamamatsu S1223-01) or apd "
                     "(Hamamatsu S12023-10) (docs/photodetector.md)")

_S1223 = PARTS["S1223_01"]
_S12023 = PARTS["S12023_10"]
#: The S12023-10's 800 nm responsivity over silicon's curve (the S1223-01's) there: the APD's
#: default spectral response is that curve scaled by this (module docstring).
_APD_SCALE = float(_S12023.responsivity_a_w(800.0) / _S1223.responsivity_a_w(800.0))


class Detector:
    """A photodetector (a kind of :data:`DETECTORS`), built as ``cls(config)``.

    The family's interface (:data:`DETECTORS` checks it when a kind registers): a kind's class
    has every member below (a subclass inherits them); its ``Config`` has
    ``responsivity_a_w`` (A/W or None), ``dark_current_a``, ``load_ohm`` and
    ``temperature_k``, which the detector physics (``photodetector.py``) reads, and may have
    ``amplifier_swing_v`` and ``amplifier_noise_nv_rthz`` (the data receiver's amplifier;
    without them no rail and no e_n)."""

    #: The kind's keys (a frozen dataclass of ``param`` fields).
    Config: ClassVar[type]
    #: The data sheet part whose curve and numbers are the defaults.
    part: ClassVar[DetectorPart]
    #: The kind's config.
    config: Any

    def __init__(self, config) -> None:
        self.config = config

    def responsivity_a_w(self, wavelength_nm: float) -> float:
        """R at unit gain (A/W): the config's, else the part's curve at the wavelength."""
        given = self.config.responsivity_a_w
        return float(given) if given is not None else self._curve(wavelength_nm)

    def _curve(self, wavelength_nm: float) -> float:
        return float(self.part.responsivity_a_w(wavelength_nm))

    @property
    def gain(self) -> float:
        """The internal gain M (1 for a PIN photodiode)."""
        return 1.0

    @property
    def excess_noise_factor(self) -> float:
        """The excess noise factor F at that gain (1 for a PIN photodiode)."""
        return 1.0

    @property
    def primary_dark_current_a(self) -> float:
        """The dark current before multiplication (A)."""
        return self.config.dark_current_a / self.gain

    @property
    def amplifier_swing_v(self) -> float:
        """The data receiver's amplifier's output swing (V): where its output saturates."""
        return float(getattr(self.config, "amplifier_swing_v", math.inf))

    @property
    def amplifier_noise_v_rthz(self) -> float:
        """The amplifier's input voltage noise e_n (V/sqrt(Hz); 0 where a kind names none)."""
        return 1e-9 * float(getattr(self.config, "amplifier_noise_nv_rthz", 0.0))

    @property
    def amplifier_current_noise_a_rthz(self) -> float:
        """The amplifier's input current noise i_n (A/sqrt(Hz); 0 where a kind names none)."""
        return 1e-15 * float(getattr(self.config, "amplifier_current_noise_fa_rthz", 0.0))

    @property
    def input_capacitance_f(self) -> float:
        """The capacitance at the amplifier's input (F): the part's junction capacitance C_t
        plus the amplifier's own input capacitance (0 where a kind names none): the RC pole's
        and the e_n C noise's."""
        return self.part.capacitance_f + 1e-12 * float(
            getattr(self.config, "amplifier_input_capacitance_pf", 0.0))


DETECTORS.contract = Detector


def _responsivity_param(unset: str):
    return param(None, lo=1e-3, hi=2.0, unset=unset,
                 doc="responsivity at unit gain at the wavelength (A/W)")


def _load_param():
    return param(1e4, lo=1.0, hi=1e12, doc="the data receiver's load: its transimpedance "
                 "amplifier's feedback resistor (assumed), the thermal noise's")


def _temperature_param():
    return param(298.15, lo=200.0, hi=400.0, doc="detector and load temperature (the data "
                 "sheets' 25 C)")


#: The data receiver's amplifier (docs/photodetector.md, "The data receiver's amplifier"):
#: its output swing on +-15 V supplies (V, assumed) and its input voltage noise
#: (nV/sqrt(Hz)): 0 by default, no op-amp named (a typical low-noise FET-input part's
#: 5 nV/sqrt(Hz) would lower the default scenario's SNR by 0.5 dB: the docs).
AMPLIFIER_SWING_V = 13.5
AMPLIFIER_NOISE_NV_RTHZ = 0.0
#: A typical low-noise FET-input op-amp's input voltage noise (nV/sqrt(Hz), assumed): what
#: the design check reckons a budget with where none is named (docs/photodetector.md).
TYPICAL_AMPLIFIER_NOISE_NV_RTHZ = 5.0


def _swing_param():
    return param(AMPLIFIER_SWING_V, lo=0.1, hi=1e3,
                 doc="the data receiver's amplifier's output swing (V): its output, the "
                 "photocurrent M (R P + R P_bg + I_d) times load_ohm, saturates there and the "
                 "data link is down (saturated; assumed: +-15 V supplies less 1.5 V)")


def _unnamed_amplifier_param(hi: float, doc: str):
    """A key of the data receiver's amplifier that is 0 (left out) unless a part is named."""
    return param(0.0, lo=0.0, hi=hi, doc=f"the data receiver's amplifier's {doc} (default 0, "
                 "left out: no op-amp named)")


def _amplifier_current_noise_param():
    return _unnamed_amplifier_param(1e6, "input current noise i_n (fA/sqrt(Hz)): i_n^2 B "
                                    "joins the noise at the bit rate; a FET-input part has "
                                    "about 1-10, a bipolar one 100-2000, against the 10 kOhm "
                                    "load's 1300")


def _amplifier_capacitance_param():
    return _unnamed_amplifier_param(1e3, "input capacitance (pF), beside the photodiode's "
                                    "C_t: the receiver's RC pole 1 / (2 pi R (C_t + C_in)) "
                                    "and the e_n C noise see their sum; a FET-input part has "
                                    "a few pF")


def _amplifier_noise_param():
    return param(AMPLIFIER_NOISE_NV_RTHZ, lo=0.0, hi=1e4,
                 doc="the data receiver's amplifier's input voltage noise e_n (nV/sqrt(Hz)): "
                 "e_n^2 B / load_ohm^2 and (2 pi C_t e_n)^2 B^3 / 3 join the noise at the bit "
                 "rate (default 0, left out: no op-amp named; a typical low-noise FET-input "
                 f"part has about {TYPICAL_AMPLIFIER_NOISE_NV_RTHZ:g}, and the design check "
                 "warns where that would not close the budget)")


@DETECTORS.register("pin")
class PinPhotodiode(Detector):
    """A silicon PIN photodiode: defaults of a Hamamatsu S1223-01 (KPIN1050E02)."""

    part = _S1223

    @dataclass(frozen=True)
    class Config:
        responsivity_a_w: float | None = _responsivity_param("the S1223-01's curve")
        dark_current_a: float = param(1e-10, lo=0.0, hi=1e-3,
                                      doc="dark current (S1223-01: about 0.1 nA at 25 C)")
        load_ohm: float = _load_param()
        temperature_k: float = _temperature_param()
        amplifier_swing_v: float = _swing_param()
        amplifier_noise_nv_rthz: float = _amplifier_noise_param()
        amplifier_current_noise_fa_rthz: float = _amplifier_current_noise_param()
        amplifier_input_capacitance_pf: float = _amplifier_capacitance_param()


@DETECTORS.register("apd")
class AvalanchePhotodiode(Detector):
    """A silicon avalanche photodiode: defaults of a Hamamatsu S12023-10 (KAPD1007E19)."""

    part = _S12023

    @dataclass(frozen=True)
    class Config:
        responsivity_a_w: float | None = _responsivity_param(
            "silicon's curve scaled to the S12023-10's 0.50 A/W at 800 nm (assumed)")
        dark_current_a: float | None = param(
            None, lo=0.0, hi=1e-3,
            unset="the S12023-10's 0.2 nA at M = 100 scaled to apd_gain (2 pA times M)",
            doc="total dark current at apd_gain, all taken as multiplied")
        load_ohm: float = _load_param()
        temperature_k: float = _temperature_param()
        amplifier_swing_v: float = _swing_param()
        amplifier_noise_nv_rthz: float = _amplifier_noise_param()
        amplifier_current_noise_fa_rthz: float = _amplifier_current_noise_param()
        amplifier_input_capacitance_pf: float = _amplifier_capacitance_param()
        apd_gain: float = param(100.0, lo=1.0, hi=1e4, doc="avalanche gain M (S12023-10: "
                                "specified at 100)")
        apd_excess_noise_factor: float | None = param(
            None, lo=1.0, hi=1e4, unset="M^0.3 (S12023-10)",
            doc="excess noise factor F at apd_gain")

    def _curve(self, wavelength_nm: float) -> float:
        return float(_S1223.responsivity_a_w(wavelength_nm)) * _APD_SCALE

    @property
    def gain(self) -> float:
        return float(self.config.apd_gain)

    @property
    def excess_noise_factor(self) -> float:
        f = self.config.apd_excess_noise_factor
        return float(f) if f is not None else excess_noise_factor(
            self.gain, x=_S12023.excess_noise_index)

    @property
    def primary_dark_current_a(self) -> float:
        """The dark current before multiplication (A): the given total at ``apd_gain`` over
        the gain, or by default the S12023-10's own, its 0.2 nA at M = 100 over 100 (the
        data sheet's total taken as all multiplied, module docstring), whatever the gain:
        the primary current does not change with the bias, so at M = 50 the part's total is
        0.1 nA, not the 0.2 nA it has at 100."""
        given = self.config.dark_current_a
        if given is None:
            return _S12023.dark_currents_a()[0]
        return given / self.gain


def make_detector(config) -> Detector:
    """The detector of kind ``config`` (a registered kind's Config)."""
    return DETECTORS.of(config)(config)


@dataclass(frozen=True)
class FilterConfig:
    """``[receiver.filter]``: the band-pass interference filter in front of the detector,
    centred on the transmitter's wavelength (signal and background alike)."""

    transmittance: float = param(0.9, lo=0.01, hi=1.0, doc="in-band transmittance (assumed)")
    bandwidth_nm: float = param(40.0, lo=0.1, hi=300.0,
                                doc="full width of the pass band: the sunlight it lets in")


@dataclass(frozen=True)
class ConcentratorConfig:
    """``[receiver.concentrator]``: an ideal non-imaging concentrator (a compound parabolic
    concentrator or a lens) on a bare photodiode; gain (n_c / n_water)^2 / sin^2(half angle)
    inside its acceptance, 0 outside (:func:`concentrator_gain`). Both indices are absolute
    (relative to vacuum, as tables and data sheets give them): the gain takes their ratio,
    so a concentrator of index 2.0263 in water of 1.333 at 30 deg gains
    (2.0263 / 1.333)^2 / 0.25 = 9.243."""

    index: float = param(1.5, lo=1.0, hi=4.0, doc="refractive index of the concentrator, "
                         "absolute (against vacuum); the gain divides it by water_index")
    half_angle_deg: float = param(30.0, lo=1.0, hi=90.0, doc="acceptance half-angle")
    water_index: float | None = param(
        None, lo=1.0, hi=2.0, unset="sea water's at the wavelength (Quan & Fry, 35 PSU, 20 C)",
        doc="absolute refractive index of the water at the concentrator's entrance (a "
        "published budget's stated value, e.g. 1.333)")
