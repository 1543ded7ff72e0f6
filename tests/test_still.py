"""The "still" tracker kind (tracking/still.py): the gimbal left still, written in a file as
``[estimator] kind = "still"``, and ``STILL_GIMBAL`` on it."""

import json

import numpy as np
import pytest

import uwoc_mj
from uwoc_mj.cli import main
from uwoc_mj.scenario import STILL_GIMBAL, load
from uwoc_mj.tracking.control import CONTROLLERS

#: The gimbal left still as it was defined on the paper's kind: no control, one scan angle of
#: 0, no search. The still kind must leave every physical column of a run as this did.
PAPER_HELD_STILL = {"controller.kind": "none", "estimator.kind": "paper",
                    "estimator.scan_deg": [0.0], "estimator.search": False}
#: The columns a tracker's estimate writes, and the supervisor's verdict on it (the paper's
#: EKF held still may diverge and be fitted again: lock_state 3); the rest are the world's
#: and the gimbal's.
ESTIMATE_COLUMNS = {"x1_hat", "phi_hat_rad", "phi_rate_hat_rad_s", "tilt_hat_rad",
                    "tilt_rate_hat_rad_s", "nis", "u", "u_tilt", "lock_state"}


def test_a_file_with_the_still_kind_loads_and_its_gimbal_never_moves_under_lqr(tmp_path):
    """On a quadrant detector started 1 deg off (beyond its 0.29 deg linear range) with the
    default LQR on both axes: neither the controllers (on an estimate that says "aligned")
    nor the supervisor's step towards a saturated difference turn the gimbal; the scan stage
    stays at rest."""
    path = tmp_path / "still.toml"
    path.write_text('name = "still_quadrant"\nduration_s = 3.0\n[transmitter]\n'
                    'beam = "gaussian"\ndivergence_deg = 5.0\noptical_power_w = 0.1\n'
                    '[receiver]\noptics = "quadrant"\naxes = ["pan", "tilt"]\n'
                    'initial_pan_deg = 1.0\n[channel]\nmodel = "physical"\n'
                    '[estimator]\nkind = "still"\n')
    s = load(path)
    assert s.estimator.kind == "still" and s.estimator.search is False
    assert s.controller.kind == "lqr"
    run = uwoc_mj.simulate(s)
    tr = run.trace
    assert float(np.abs(tr["gimbal_rate_cmd_rad_s"]).max()) == 0.0
    assert float(np.abs(tr["tilt_rate_cmd_rad_s"]).max()) == 0.0
    assert float(np.abs(tr["psi_rad"]).max()) < 1e-12
    # The transmitter is still: so is the pointing error, about 1 deg off all run (the
    # detector sits off the pan axis: 1.01 deg).
    phi_deg = np.degrees(tr["phi_rad"])
    assert np.ptp(phi_deg) < 1e-9 and phi_deg[0] == pytest.approx(1.0, abs=0.02)
    assert np.all(tr["phi_hat_rad"] == 0.0) and np.all(np.isnan(tr["nis"]))
    # x1_hat is the last sample with signal (every sample has it here).
    np.testing.assert_array_equal(tr["x1_hat"], tr["v_d"])
    assert run.metrics["estimation_rmse_phi_deg"] == pytest.approx(
        float(np.sqrt(np.mean(phi_deg ** 2))), rel=1e-12)
    assert run.metrics["estimator_fading"] == "ignored"


def test_the_still_kind_refuses_a_search(tmp_path, capsys):
    path = tmp_path / "search.toml"
    path.write_text('name = "s"\n[estimator]\nkind = "still"\nsearch = true\n')
    assert main(["run", str(path), "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert str(path) in err and "never searches" in err
    assert "estimator.search: expected false" in err


@pytest.mark.parametrize("name", ["default", "belief_lens", "quadrant"])
def test_still_gimbal_on_the_still_kind_leaves_every_physical_column_as_the_paper_held_still(
        name):
    """STILL_GIMBAL (the still kind) against the paper's kind held still, 4 s: every column
    but the estimate's bit for bit (in view, the pointing errors, V_d, the gimbal's rates and
    commands); u is 0 in both (its sign of zero may differ)."""
    assert STILL_GIMBAL["estimator.kind"] == "still"
    new = uwoc_mj.simulate(name, duration_s=4.0, overrides=STILL_GIMBAL).trace
    old = uwoc_mj.simulate(name, duration_s=4.0, overrides=PAPER_HELD_STILL).trace
    assert list(new) == list(old)
    for column in new:
        if column in ESTIMATE_COLUMNS:
            continue
        assert new[column].tobytes() == old[column].tobytes(), column
    for column in ("u", "u_tilt"):  # nan on an axis the run does not have
        assert np.array_equal(np.abs(new[column]), np.abs(old[column]), equal_nan=True)
        assert np.all(np.nan_to_num(new[column]) == 0.0)
    assert float(np.mean(new["in_view"])) == float(np.mean(old["in_view"]))


@pytest.mark.parametrize("controller", CONTROLLERS.names())
def test_no_controller_turns_a_still_gimbal(controller):
    """Every registered controller kind, on the still kind's "aligned" estimate, on a swaying
    transmitter seen by a quadrant detector 1 deg off: no rate is ever sent."""
    run = uwoc_mj.simulate("quadrant", duration_s=1.0, overrides={
        "estimator.kind": "still", "controller.kind": controller,
        "receiver.initial_pan_deg": 1.0})
    assert float(np.abs(run.trace["gimbal_rate_cmd_rad_s"]).max()) == 0.0
    assert float(np.abs(run.trace["tilt_rate_cmd_rad_s"]).max()) == 0.0


def test_run_help_says_what_still_sets(capsys):
    """``run --help`` names each of STILL_GIMBAL's values (not the paper's kind it once used)."""
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    still = text[text.index("--still leave"):text.index("--plots also")]
    for key, value in STILL_GIMBAL.items():
        shown = str(value).lower() if isinstance(value, bool) else str(value)
        assert f"{key.split('.')[-1]} = {shown}" in still, (key, still)
    assert "paper" not in still and "scan_deg" not in still


def test_the_check_on_a_still_file_never_advises_the_search_it_refuses(tmp_path, capsys):
    """``uwoc-mj check`` on a still scenario with ``search_after_s`` set: the key is named as
    not read, and the advice is to remove it, not ``search = true`` (which the kind refuses)."""
    path = tmp_path / "still.toml"
    path.write_text('name = "s"\nduration_s = 1.0\n[estimator]\nkind = "still"\n'
                    'search_after_s = 3.0\n')
    assert main(["check", str(path), "--no-motion"]) == 0
    out = capsys.readouterr().out
    lines = [line.strip() for line in out.splitlines() if "is not read" in line]
    assert lines == ['WARNING: estimator.search_after_s = 3 is not read: estimator.kind = '
                     '"still" never searches; remove it']


def test_the_check_judges_the_still_kind_under_a_controller_as_a_gimbal_held_still(capsys):
    """``check quadrant --estimator still`` keeps quadrant's LQR, which the still kind's
    "aligned" estimate leaves at zero: the check gives the held gimbal's verdict (the share of
    the motion beyond the light's view) and none of a tracker's (its scan, its backlash), and
    names the key that would let a tracker act."""
    code = main(["check", "quadrant", "--estimator", "still"])
    out = capsys.readouterr().out
    assert code == 1, out
    verdicts = [line.strip() for line in out.splitlines() if line.strip().startswith(
        ("INFEASIBLE:", "WARNING:"))]
    assert any("the gimbals are held still" in v for v in verdicts), verdicts
    assert not any("scan" in v or "backlash" in v for v in verdicts), verdicts
    held = next(v for v in verdicts if "held still" in v)
    assert held.endswith("(estimator.kind)"), held


def test_a_still_gimbal_under_lqr_says_its_controller_is_idle(tmp_path, capsys):
    """``--estimator still`` keeps the file's LQR, whose command on an estimate that always
    says aligned is 0: metrics.json and the summary say the controller is idle (they said
    "controller lqr" as if it ran); a run with a tracker that steers says nothing of it."""
    path = tmp_path / "s.toml"
    path.write_text('name = "s"\nduration_s = 0.5\n')
    assert main(["run", str(path), "--estimator", "still", "--out", str(tmp_path / "a")]) == 0
    out = capsys.readouterr().out
    assert "controller lqr idle (the still estimator holds the gimbal still" in out
    values = json.loads((tmp_path / "a" / "metrics.json").read_text())
    assert values["controller"] == "lqr" and values["controller_idle"] is True
    assert main(["run", str(path), "--out", str(tmp_path / "b")]) == 0
    assert "idle" not in capsys.readouterr().out
    assert json.loads((tmp_path / "b" / "metrics.json").read_text())["controller_idle"] is False
