"""benchmarks/loss_causes.py: a belief run's periods out of view with the light there, each
named by what drove the gimbal, read without changing the run."""

import numpy as np
import pytest

import uwoc_mj


@pytest.fixture(scope="module")
def tool(load_benchmark):
    return load_benchmark("loss_causes")


def _case(initial_pan_deg: float) -> dict:
    """A still 2 deg laser 5 m from a one-axis lens receiver (2.86 deg half field of view)
    started ``initial_pan_deg`` off, 4 s."""
    table = {
        "name": "hand", "seed": 3, "duration_s": 4.0,
        "water": {"preset": "clear_ocean"},
        "transmitter": {"position_m": [5.0, 0.0, 2.0], "wavelength_nm": 520.0,
                        "beam": "gaussian", "divergence_deg": 2.0, "beam_waist_m": 1e-3,
                        "optical_power_w": 0.1},
        "receiver": {"optics": "lens", "focal_length_m": 0.02, "detector_diameter_m": 0.002,
                     "spot_diameter_m": 0.0004, "aperture_diameter_m": 0.029,
                     "axes": ["pan"], "initial_pan_deg": initial_pan_deg},
        "channel": {"model": "physical"},
        "estimator": {"kind": "belief"},
        "controller": {"kind": "lqr"},
    }
    info = {"index": 0, "family": "lens_focused", "motion": "still", "two_axes": False,
            "turbulence": False, "inside": False, "half_fov_deg": 2.86}
    return {"table": table, "info": info}


def test_the_rows_are_one_a_period_and_the_run_is_the_same(tool):
    table = _case(8.0)["table"]
    rows, trace, _ = tool.recorded_run(table)
    plain = uwoc_mj.simulate(table).trace
    assert len(rows) == len(trace["t_s"]) == 40
    for key in ("phi_rad", "u", "psi_rad", "lock_state"):  # recorded and plain, bit for bit
        assert np.array_equal(trace[key], plain[key], equal_nan=True)
    assert np.array_equal([r["u"][0] for r in rows], trace["u"])
    assert all(r["std"][0] > 0.0 for r in rows)


def test_a_start_outside_the_view_is_lost_to_the_search_not_the_tracking(tool):
    r = tool.classify(_case(8.0))  # 2.8 half fields of view out: the search finds it
    assert r["light_available"] == 1.0 and r["in_view"] < 1.0
    assert sum(r["causes"].values()) == len(r["lost"]) == round((1.0 - r["in_view"]) * 40)
    assert r["causes"]["search"] > 0 and r["causes"]["axis"] + r["causes"]["probe"] == 0
    assert r["lost"][0] == 0  # from the start


def test_the_2026_report_half_is_not_run(tool, monkeypatch):
    monkeypatch.setattr("sys.argv", ["loss_causes.py", "--zoo-seed", "2026", "--half", "all",
                                     "--only", "1"])
    with pytest.raises(SystemExit, match="only --half tune"):
        tool.main()
