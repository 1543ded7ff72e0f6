"""The design check at the ends of the ranges (fresh18, 25 Dec 2026): where the background's
DC alone puts the data receiver's amplifier at its swing (the rail at 0 W), and a link too
long for any power (3584 dB short at 2 km). Both raised in the check (a math domain error,
an overflow): `uwoc-mj check` printed a traceback (exit 1) and a run's head said "check:
skipped (ValueError: math domain error)"."""

import math

from uwoc_mj.design.check import check
from uwoc_mj.scenario import from_dict


def test_the_background_alone_at_the_rail_is_refused_with_its_own_advice():
    s = from_dict({"receiver": {"detector": {"kind": "apd"}}, "channel": {"ambient_w_m2": 1e4}})
    checked = check(s, motion=False)
    (rail,) = [v for v in checked.verdicts if "amplifier saturates" in v.reason]
    assert rail.level == "infeasible" and not checked.feasible
    # by hand: the background on the APD's 1 mm disc through the 0.9 filter, times M R
    # (R = 0.356 x 0.50 / 0.528 at 520 nm, M = 100), plus the 2 pA primary dark current x M
    p_bg = 1e4 * math.pi * 0.5e-3 ** 2 * 0.9
    i = 100 * (0.356 * 0.50 / 0.528 * p_bg + 2e-12)
    assert f"{i * 1e4:.3g} V" in rail.change and "background's DC alone" in rail.change
    assert "lower receiver.detector.load_ohm to <" in rail.change


def test_a_link_no_power_closes_is_refused_without_a_power():
    s = from_dict({"transmitter": {"position_m": [2000.0, 0.0, 2.0]}})
    checked = check(s, motion=False)
    (short,) = [v for v in checked.verdicts if "budget closes only within" in v.reason]
    assert short.level == "infeasible"
    assert "raise transmitter.optical_power_w (or average_power_w)" in short.change
    assert checked.aligned.margin_db < -3000


def test_the_command_gives_verdicts_not_a_traceback(tmp_path):
    import subprocess
    import sys

    from helpers import import_root
    path = tmp_path / "bright.toml"
    path.write_text('name = "bright"\n[receiver.detector]\nkind = "apd"\n'
                    '[channel]\nambient_w_m2 = 10000.0\n')
    done = subprocess.run([sys.executable, "-m", "uwoc_mj", "check", str(path), "--no-motion"],
                          capture_output=True, text=True, timeout=300, cwd=tmp_path,
                          env={"PYTHONPATH": import_root(), "PATH": "/usr/bin:/bin",
                               "MUJOCO_GL": "egl", "PYTHONSAFEPATH": "1"})
    assert done.returncode == 1, done.stderr
    assert "Traceback" not in done.stderr + done.stdout
    assert "verdict: INFEASIBLE" in done.stdout
