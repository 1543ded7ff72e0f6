"""benchmarks/first_light_fits.py: each first-light fit of a belief run, the still and the
moving fit and which was taken, read without changing the run."""

import numpy as np
import pytest

import uwoc_mj


@pytest.fixture(scope="module")
def tool(load_benchmark):
    return load_benchmark("first_light_fits")


def _table(initial_pan_deg: float) -> dict:
    """A still 2 deg laser 5 m from a one-axis lens receiver (2.86 deg half field of view)
    started ``initial_pan_deg`` off, 4 s."""
    return {
        "name": "hand", "seed": 3, "duration_s": 4.0,
        "water": {"preset": "clear_ocean"},
        "transmitter": {"position_m": [5.0, 0.0, 2.0], "wavelength_nm": 520.0,
                        "beam": "gaussian", "divergence_deg": 2.0, "beam_waist_m": 1e-3,
                        "optical_power_w": 0.1},
        "receiver": {"optics": "lens", "focal_length_m": 0.02, "detector_diameter_m": 0.002,
                     "spot_diameter_m": 0.0004, "aperture_diameter_m": 0.03,
                     "axes": ["pan"], "initial_pan_deg": initial_pan_deg},
        "channel": {"model": "physical"},
        "estimator": {"kind": "belief"},
        "controller": {"kind": "lqr"},
    }


def test_a_still_transmitters_fits_are_recorded_and_the_run_is_the_same(tool):
    table = _table(1.0)
    rows, trace = tool.recorded_fits(table)
    plain = uwoc_mj.simulate(table).trace
    for key in ("phi_rad", "u", "psi_rad", "lock_state"):  # recorded and plain, bit for bit
        assert np.array_equal(trace[key], plain[key], equal_nan=True)
    assert rows and rows[0]["k"] == rows[0]["samples"] - 1 == 7  # the run's first turn
    first = rows[0]
    assert first["lit"] == 8 and first["taken"] == "still"  # a still transmitter: no rate
    assert first["moving"] is not None
    assert first["still"].score - first["moving"].score >= -1e-9
    assert abs(first["moving"].rate_deg[0]) < 0.1
    lines = tool.fit_table({"table": table, "info": {
        "index": 0, "family": "lens_focused", "motion": "still", "half_fov_deg": 2.86}})
    assert len(lines.splitlines()) == 2 + len(rows) and lines.splitlines()[2].endswith("still")
