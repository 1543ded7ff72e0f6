"""The waves' and the current's medium velocity in floats, each period: the numpy arithmetic
it replaces (``current + wave_velocity(...)``, ``current + variation * sin``), bit for bit,
written straight into MuJoCo's wind."""

import math

import numpy as np
from helpers import scenario

from uwoc_mj.motion.drift import wave_velocity, wave_velocity_xyz
from uwoc_mj.runner import Run


def _bits(values) -> list[int]:
    return np.asarray(values, dtype=float).view(np.int64).ravel().tolist()


def _loop(drift: dict, current=(0.013, -0.021, 0.004)):
    loop = Run(scenario(duration_s=1.0, water={"current_m_s": list(current),
                                               "surface_z_m": 6.0},
                        transmitter={"drift": drift})).loop
    loop.begin()
    return loop


def test_the_waves_velocity_in_floats_is_the_arrays():
    drift = _loop({"kind": "waves", "height_m": 0.7, "direction_deg": 33.0}).disturbance
    rng = np.random.default_rng(11)
    for depth, k in ((6.0, drift._k), (900.0, 0.9)):  # shallow, and the deep-water branch
        for _ in range(500):
            p, t = rng.uniform(-10.0, 10.0, 3), float(rng.uniform(0.0, 100.0))
            want = wave_velocity(drift.config, depth, k, p, t)
            assert _bits(wave_velocity_xyz(drift.config, depth, k, p.tolist(), t)) == \
                _bits(want)


def test_the_drifts_wind_is_the_numpy_sum_bit_for_bit():
    loop = _loop({"kind": "waves", "height_m": 0.7, "direction_deg": 33.0})
    waves, wind = loop.disturbance, loop.world.model.opt.wind
    for k in range(40):
        t = 0.37 * k
        waves._drive(k, t)
        assert _bits(wind) == _bits(waves.current + wave_velocity(
            waves.config, waves.depth_m, waves._k, waves._pos, t))
    loop = _loop({"kind": "current", "variation_m_s": [0.03, 0.01, 0.002],
                  "variation_period_s": 7.0})
    current, wind = loop.disturbance, loop.world.model.opt.wind
    for k in range(40):
        t = 0.37 * k
        current._drive(k, t)
        assert _bits(wind) == _bits(current.current + current._variation * math.sin(
            2.0 * math.pi / 7.0 * t))


def test_the_sway_reference_is_computed_in_floats_with_the_arrays_numbers(monkeypatch):
    from uwoc_mj.motion import drift as drift_module

    loop = _loop({"kind": "sway", "amplitude_m": [0.1, 0.5, 0.05], "period_s": 7.0})
    sway = loop.disturbance
    got = []
    reference = drift_module.sway_reference
    monkeypatch.setattr(drift_module, "sway_reference",
                        lambda *a: got.append(reference(*a)) or got[-1])
    for k in range(20):
        sway._drive(k, 0.1 * k)
        want = reference(sway.config, sway.start, 0.1 * k)  # the numpy start's numbers
        assert all(type(v) is float for part in got[-1] for v in part)
        assert _bits(got[-1]) == _bits(want)
