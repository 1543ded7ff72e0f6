"""benchmarks/unseen_vs_still.py: a tracker's run against the still gimbal's, period by period;
the lost periods classed and the still run's margin there, checked on traces made by hand,
and the belief's recording leaving the run as it is."""

import numpy as np
import pytest

import uwoc_mj


@pytest.fixture(scope="module")
def tool(load_benchmark):
    return load_benchmark("unseen_vs_still")


def _trace(phi_deg, psi_deg, power_w, up, loss_db, state):
    n = len(phi_deg)
    return {"phi_rad": np.radians(np.asarray(phi_deg, float)),
            "tilt_rad": np.zeros(n), "psi_rad": np.radians(np.asarray(psi_deg, float)),
            "psi_tilt_rad": np.zeros(n), "received_power_w": np.asarray(power_w, float),
            "link_up": np.asarray(up, float), "pointing_loss_db": np.asarray(loss_db, float),
            "lock_state": np.asarray(state, float),
            "off_axis_rad": np.radians(np.abs(np.asarray(phi_deg, float))
                                       + np.asarray(psi_deg, float)),
            "in_view": (np.asarray(loss_db, float) < 10.0).astype(float)}


def test_lost_periods_are_classed_and_the_margin_is_the_still_runs(tool):
    # still: up in periods 0-3 at 1.0, 1.1, 2.0, 4.0 (the floor 1.0: margins 0, 0.41, 3.01,
    # 6.02 dB); the tracker's probe costs 0.5 dB everywhere (periods 0, 1 lost) and its axis
    # is 5 deg off in period 4 (out of view, dark), where the still run is pointed but down.
    still = _trace([0, 0, 0, 0, 0], [0] * 5, [1.0, 1.1, 2.0, 4.0, 0.5], [1, 1, 1, 1, 0],
                   [0.0] * 5, [0] * 5)
    g = 10 ** -0.05
    trk = _trace([0, 0, 0, 0, 5], [20] * 5, [g, 1.1 * g, 2.0 * g, 4.0 * g, 0.0],
                 [0, 0, 1, 1, 0], [0.5, 0.5, 0.5, 0.5, 60.0], [4, 4, 4, 4, 2])
    c = tool.compare(trk, still)
    assert c["view"]["lost"] == 1 and c["view"]["axis"] == 1 and c["view"]["probe"] == 0
    assert c["view"]["states"] == {2: 1} and c["view"]["gained"] == 0
    up = c["up"]
    assert up["lost"] == 2 and up["probe"] == 2 and up["axis"] == 0 and up["dark"] == 0
    assert up["states"] == {4: 2}
    np.testing.assert_allclose(up["still_margin_db"], [0.0, 10 * np.log10(1.1)], atol=1e-12)
    np.testing.assert_allclose(up["spent_db"], [0.5, 0.5], atol=1e-12)
    s = tool.summary(trk)
    assert s["in_view"] == 0.8 and s["up"] == 0.4 and s["psi_deg"] == pytest.approx(20.0)
    assert s["states"] == {2: 0.2, 4: 0.8}


def test_the_belief_is_recorded_a_row_a_period_and_the_run_is_the_same(tool):
    over = {"duration_s": 2.0, "estimator.kind": "belief"}
    trace, ends = tool.recorded("default", 4, over)
    plain = uwoc_mj.simulate("default", seed=4, overrides=over).trace
    assert list(ends) == [0] and len(ends[0]) == len(trace["t_s"]) == 20
    for key in ("phi_rad", "received_power_w", "link_up", "lock_state"):
        np.testing.assert_array_equal(trace[key], np.asarray(plain[key]))
    row = ends[0][-1]
    assert row["R"] > 0.0 and 0.0 <= row["conf"] <= 1.0 and row["std"] > 0.0
