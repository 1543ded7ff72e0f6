"""benchmarks/first_light_fits.py: each first-light fit of a belief run, the still and the
moving fit and which was taken, read without changing the run."""

import numpy as np
import pytest
from test_loss_causes import _case

import uwoc_mj


@pytest.fixture(scope="module")
def tool(load_benchmark):
    return load_benchmark("first_light_fits")


def _table(initial_pan_deg: float) -> dict:
    """tests/test_loss_causes.py's hand lens case (a still 2 deg laser 5 m from a one-axis
    lens receiver, 2.86 deg half field of view, 4 s) started ``initial_pan_deg`` off."""
    return _case(initial_pan_deg)["table"]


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
