"""The waves' and the current's medium velocity in floats, each period: the numpy arithmetic
it replaces (``current + wave_velocity(...)``, ``current + variation * sin``), bit for bit,
written straight into MuJoCo's wind."""

import math

import numpy as np
from helpers import scenario

from uwoc_mj.motion.drift import _SINH_SAFE, wave_velocity, wave_velocity_xyz
from uwoc_mj.runner import Run


def _bits(values) -> list[int]:
    return np.asarray(values, dtype=float).view(np.int64).ravel().tolist()


def _wave_velocity_reference(drift, depth_m, k, position_m, t) -> np.ndarray:
    """Airy's orbital velocity, written here apart from drift.py (the depth clamped with
    min and max; cosh(kz)/sinh(kh) as exponentials of k (z - h) from kh = _SINH_SAFE)."""
    omega = 2.0 * math.pi / drift.wave_period_s
    heading = math.radians(drift.direction_deg)
    along = math.cos(heading) * position_m[0] + math.sin(heading) * position_m[1]
    z = min(max(position_m[2], 0.0), depth_m)
    phase = k * along - omega * t
    amplitude = math.pi * drift.height_m / drift.wave_period_s
    if k * depth_m < _SINH_SAFE:
        scale = amplitude / math.sinh(k * depth_m)
        cosh_kz, sinh_kz = math.cosh(k * z), math.sinh(k * z)
    else:
        scale = amplitude * 2.0 / (1.0 - math.exp(-2.0 * k * depth_m))
        below = k * (z - depth_m)
        cosh_kz = 0.5 * (math.exp(below) + math.exp(below - 2.0 * k * z))
        sinh_kz = 0.5 * (math.exp(below) - math.exp(below - 2.0 * k * z))
    horizontal = scale * cosh_kz * math.cos(phase)
    return np.array([horizontal * math.cos(heading), horizontal * math.sin(heading),
                     scale * sinh_kz * math.sin(phase)])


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
            want = _wave_velocity_reference(drift.config, depth, k, p, t)
            assert _bits(wave_velocity_xyz(drift.config, depth, k, p.tolist(), t)) == \
                _bits(want)
            assert _bits(wave_velocity(drift.config, depth, k, p, t)) == _bits(want)


def test_the_drifts_wind_is_the_numpy_sum_bit_for_bit():
    loop = _loop({"kind": "waves", "height_m": 0.7, "direction_deg": 33.0})
    waves, wind = loop.disturbance, loop.world.model.opt.wind
    for k in range(40):
        t = 0.37 * k
        waves._drive(k, t)
        assert _bits(wind) == _bits(waves.current + _wave_velocity_reference(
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
