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


def test_the_probe_odds_are_the_posteriors_chance_of_the_view(tool):
    """``probe_odds`` against the normal distribution by hand: a one-axis lens belief started
    with its posterior a Gaussian 0.3 deg off the gimbal's axis (asked std 0.4 deg), still: P(in
    view) with the detector at psi is P(|e + psi| <= R), e ~ N(0.3, s^2) (R the in-view
    radius, s the posterior's std, the start's floored), to the grid's resolution."""
    from scipy.stats import norm

    from uwoc_mj.tracking.belief import BeliefTracker

    def lens(theta_deg):
        return 0.5 * (1.0 - np.tanh((theta_deg - 2.5) / 0.3))

    t = BeliefTracker(n_axes=1, half_fov_deg=3.0, response=lens, scan_reach_deg=5.0)
    t.start_from(1.0, [0.3], 0.4)
    big_r, s = t.in_view_deg, float(t.std_deg[0])  # the prior's std floored: 0.6 deg here
    assert float(t.G[0] - t.mean[0]) == pytest.approx(0.3) and s >= 0.4
    for psi in (0.0, 1.5, -1.5, 2.2, -2.2):
        p_probe, p_hold = tool.probe_odds(t, (psi,))
        m = 0.3 + psi
        want = norm.cdf((big_r - m) / s) - norm.cdf((-big_r - m) / s)
        assert p_probe == pytest.approx(want, abs=0.02)  # the grid: nodes 0.1 deg apart
        assert p_hold == pytest.approx(norm.cdf((big_r - 0.3) / s)
                                       - norm.cdf((-big_r - 0.3) / s), abs=0.02)
    # the far side away from the believed transmitter costs view, the near side not
    assert tool.probe_odds(t, (2.2,))[0] < tool.probe_odds(t, (-2.2,))[0] <= 1.0


def test_the_odds_are_kept_per_lit_tracked_period_and_binned(tool):
    r = tool.classify(_case(0.5))  # started in view: tracked from the first-light fit
    assert r["odds"] and all(-1e-9 <= v <= 1.0 + 1e-9 for o in r["odds"] for v in o[:2])
    table = tool.odds_table([r])
    counted = sum(int(line.split()[2]) for line in table.splitlines()[1:-1])
    assert counted == len(r["odds"])
    assert f"of {len(r['odds'])} periods" in table
