"""benchmarks/gate_table.py: the gate's rows, one per period, read without changing the run."""

import tomllib
from pathlib import Path

import numpy as np
import pytest

import uwoc_mj

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def tool(load_benchmark):
    return load_benchmark("gate_table")


def test_the_gate_is_read_once_a_period_and_the_run_is_the_same(tool):
    with open(ROOT / "scenarios" / "turbulence.toml", "rb") as f:
        table = tomllib.load(f)
    table["duration_s"] = 3.0
    rows, trace = tool.gate_rows(table)
    plain = uwoc_mj.simulate({**table, "estimator": {"kind": "belief"}}).trace
    assert len(rows) == len(trace["t_s"]) == 30
    for key in ("phi_rad", "u", "psi_rad", "lock_state"):  # wrapped and plain, bit for bit
        assert np.array_equal(trace[key], plain[key], equal_nan=True)
    # The u the table gives is the trace's command (eq. 6's u_k, deg per period^2), and the
    # run makes at least one move for it to show.
    u = np.array([r["u"] for r in rows])
    assert np.array_equal(u, trace["u"]) and np.any(u != 0.0)
    assert {type(r["verdict"]) for r in rows} <= {bool, type(None)}
    assert all(r["std"] > 0.0 for r in rows)
    assert all(r["white_snr"] > 0.0 and type(r["still"]) is bool for r in rows)


def test_the_2026_report_half_is_not_run(tool, monkeypatch):
    monkeypatch.setattr("sys.argv", ["gate_table.py", "--zoo-seed", "2026", "--half", "all",
                                     "--case", "1"])
    with pytest.raises(SystemExit, match="only --half tune"):
        tool.main()
