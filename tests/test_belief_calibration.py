"""benchmarks/belief_calibration.py: the posterior's z per period, the tracker's updates
matched to the trace's rows by their scan offset."""

import math

import numpy as np
import pytest
from scipy.stats import norm


@pytest.fixture(scope="module")
def tool(load_benchmark):
    return load_benchmark("belief_calibration")


def test_z_skips_rows_without_an_update_and_reads_both_axes(tool):
    # Rows 0-1 are a first-light turn (no update), row 3 a coast; the updates are at rows
    # 2 and 4, whose scan offsets (deg) they carry.
    trace = {"psi_rad": np.radians([0.0, 7.0, 4.0, -3.0, 9.0]),
             "phi_rad": np.radians([1.0, 1.0, 2.0, 5.0, -1.0]),
             "tilt_rad": np.radians([0.0, 0.0, 0.5, 0.0, 3.0])}
    posterior = [(4.0, [1.0, 1.5], [0.5, 0.25]), (9.0, [1.0, 1.0], [2.0, 4.0])]
    z = tool.z_values(posterior, trace)
    # (2 - 1) / 0.5, (0.5 - 1.5) / 0.25, (-1 - 1) / 2, (3 - 1) / 4
    np.testing.assert_allclose(z, [2.0, -4.0, -1.0, 0.5], rtol=1e-12)


def test_two_sigma_share_is_the_normal_tail(tool):
    assert tool.TWO_SIGMA_SHARE == pytest.approx(0.0455003, abs=1e-7)
    assert math.isclose(tool.TWO_SIGMA_SHARE, 2.0 * norm.sf(2.0), rel_tol=1e-12)
