"""The channel's compiled measurement (optics/channel.c's ``uwoc_channel_measure``, bound by
``Channel._bind_measure``) against ``Channel.measure``'s own Python (the same method with the
compiled call off): the paper's chain on the paper's LED, with R_sys and with the detector's
noise, on random geometries from dark to the fading cap, nan and the cosines' clips
included, bit for bit (a nan as a nan of either sign: ``_fields``); where Python raises it
raises; it stands in only for the classes' own methods; a run's trace is the same with it
and without it."""

import math

import numpy as np
import pytest
from helpers import scenario

from uwoc_mj.optics import channel as channel_module
from uwoc_mj.optics import channel_native
from uwoc_mj.optics.beams import LambertianBeam
from uwoc_mj.optics.chains import PaperChain
from uwoc_mj.optics.channel import Geometry, Measurement
from uwoc_mj.optics.receivers import Response
from uwoc_mj.runner import Run

pytestmark = pytest.mark.skipif(
    getattr(channel_native.module(), "measure", None) is None,
    reason="uwoc_mj.optics._channel is not built")

#: The detector's noise in daylight (every term of its variance non-zero).
DETECTOR = {"noise_model": "photodetector", "ambient_w_m2": 5.0}


def _channel(**channel):
    loop = Run(scenario(duration_s=0.5, channel=channel)).loop
    loop.begin()
    return loop.receiver.channel


def _fields(m: Measurement) -> list:
    """Each field as its float's bits, bools as bools, and a nan as "nan": the sign of a nan
    made from two nans (nan * nan) is the first operand's on this machine, and which one is
    first is the compiler's choice for a commutative operation, CPython's own build's as
    much as channel.c's, not the numbers'."""
    return [v if isinstance(v, bool) else "nan" if math.isnan(v)
            else np.float64(v).view(np.int64).item() for v in m]


def _both(ch, unit_noise, fading, geometry):
    """(compiled, reference) measurements of ``geometry``."""
    compiled = ch._measure_native
    got = ch.measure(unit_noise, fading, None, geometry)
    ch._measure_native = None
    try:
        want = ch.measure(unit_noise, fading, None, geometry)
    finally:
        ch._measure_native = compiled
    return got, want


def _pick(rng, special, lo, hi):
    return special[rng.integers(len(special))] if rng.random() < 0.3 else rng.uniform(lo, hi)


@pytest.mark.parametrize("chain", [{}, DETECTOR], ids=["r_sys", "detector"])
def test_the_compiled_measurement_is_the_pythons_bit_for_bit(chain):
    ch = _channel(**chain)
    assert ch._measure_native is not None
    assert ch.chain.detector_noise == bool(chain)
    rng = np.random.default_rng(11)
    nan = math.nan
    cosines = (1.0, -1.0, 0.0, -0.0, 1.0 + 1e-12, -1.0 - 1e-12, 1e-300, nan)
    capped = 0
    for _ in range(20000):
        dist = 10.0 ** rng.uniform(-3.0, 2.0) if rng.random() > 0.02 else nan
        cos_theta = _pick(rng, cosines, -1.1, 1.1)
        cos_off = _pick(rng, cosines, -1.1, 1.1)
        fraction = _pick(rng, (0.0, 1e-9, 1.0, ch.rho_aligned, nan), 0.0, 1.2)
        clear = (0.0, 1.0, 3.0 / 7.0, nan)[rng.integers(4)] if rng.random() < 0.5 else 1.0
        fading = _pick(rng, (1.0, 0.0, nan, 1e300), 0.0, 3.0)
        if rng.random() < 0.1:
            fading = 10.0 ** rng.uniform(4.0, 14.0)  # where the aperture's cap may bind
        unit_noise = _pick(rng, (0.0, nan, -40.0), -4.0, 4.0)
        geometry = Geometry(dist, cos_theta, cos_off, rng.normal(), rng.normal(),
                            Response(fraction, nan, nan, (0.0, 0.0, 0.0, 0.0)), clear)
        got, want = _both(ch, unit_noise, fading, geometry)
        assert type(got) is Measurement
        assert _fields(got) == _fields(want), (geometry, fading, unit_noise)
        capped += got.fading < fading
    assert capped > 50  # the fading cap was met


def test_where_python_raises_the_compiled_measurement_does_too():
    """A zero distance: the compiled call declines (None) and the reference raises."""
    ch = _channel()
    geometry = Geometry(0.0, 1.0, 1.0, 0.0, 0.0,
                        Response(1.0, math.nan, math.nan, (0.0,) * 4), 1.0)
    assert ch._measure_native(0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 1.0, 1.0, 0.0) is None
    with pytest.raises(ZeroDivisionError):
        ch.measure(0.0, 1.0, None, geometry)


def test_it_stands_in_only_for_the_classes_own_methods(monkeypatch):
    ch = _channel()
    assert ch._bind_measure() is not None
    ch.beam.pattern = lambda cos_theta: 0.5  # on the object
    assert ch._bind_measure() is None
    del ch.beam.pattern
    monkeypatch.setattr(PaperChain, "read", lambda self, s, p, n: s)  # on the class
    assert ch._bind_measure() is None
    monkeypatch.undo()
    assert ch._bind_measure() is not None
    monkeypatch.setattr(LambertianBeam, "effective_pattern", lambda self, c, d, a: 1.0)
    assert ch._bind_measure() is None


@pytest.mark.parametrize("sections", [
    {"channel": {"model": "physical"}},
    {"transmitter": {"beam": "gaussian", "divergence_deg": 5.0}},
    {"receiver": {"optics": "quadrant"}, "transmitter": {"beam": "gaussian",
                                                          "divergence_deg": 5.0}},
], ids=["physical_chain", "gaussian_beam", "quadrant"])
def test_other_kinds_keep_the_pythons_measurement(sections):
    loop = Run(scenario(duration_s=0.5, **sections)).loop
    assert loop.receiver.channel._measure_native is None


@pytest.mark.parametrize("chain", [{}, DETECTOR], ids=["r_sys", "detector"])
def test_a_runs_trace_is_the_same_without_it(chain, monkeypatch):
    s = scenario(duration_s=1.5, channel=chain)
    with_it = Run(s).loop
    with_it.run()
    monkeypatch.setattr(channel_module.Channel, "_bind_measure", lambda self: None)
    without = Run(s).loop
    assert without.receiver.channel._measure_native is None
    without.run()
    a, b = with_it.trace.filled, without.trace.filled
    assert a.shape == b.shape and a.tobytes() == b.tobytes()
