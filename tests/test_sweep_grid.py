"""Parameter grids: run folders named by grid point, summaries with a column per key, sweep
files, resumable sweeps, plots of results, and the same folders on the Ray engine."""

import csv
import json
import os

import pytest

from uwoc_mj.cli import main

GRID = ['--grid', 'water.preset=["coastal","clear_ocean"]',
        '--grid', 'transmitter.position_m=[[4.0,0.0,2.0],[6.0,0.0,2.0]]']
FLAGS = ["--seeds", "0-1", "--controllers", "lqr,none", "--duration-s", "2", "--jobs", "2"]


def _rows(path):
    with path.open(newline="") as handle:
        return list(csv.DictReader(handle))


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    out = tmp_path_factory.mktemp("grid") / "sweep"
    assert main(["sweep", "still_water", *GRID, *FLAGS, "--out", str(out)]) == 0
    return out


def test_every_grid_point_is_an_ordinary_run_folder(swept, tmp_path):
    rows = _rows(swept / "summary.csv")
    assert len(rows) == 2 * 2 * 2 * 2
    assert list(rows[0])[:4] == ["water.preset", "transmitter.position_m", "controller", "seed"]
    assert {r["transmitter.position_m"] for r in rows} == {"4,0,2", "6,0,2"}
    folder = swept / "water.preset=clear_ocean" / "transmitter.position_m=6,0,2" / "lqr-seed1"
    # The same bytes `uwoc-mj run` writes for that resolved scenario.
    again = tmp_path / "again"
    assert main(["run", str(folder / "scenario.toml"), "--out", str(again)]) == 0
    for name in ("trace.csv", "scenario.toml"):
        assert (again / name).read_bytes() == (folder / name).read_bytes()
    summary = (swept / "summary.md").read_text()
    assert summary.count("| clear_ocean | 6,0,2 | lqr | 2 |") == 1
    assert (swept / "plots" / "metrics_vs_transmitter.position_m.png").stat().st_size > 10_000
    plan = json.loads((swept / "sweep.json").read_text())
    assert plan["grid"]["water.preset"] == ["coastal", "clear_ocean"]


def test_a_bad_grid_key_or_value_is_refused_before_anything_runs(tmp_path, capsys):
    out = tmp_path / "bad"
    assert main(["sweep", "still_water", "--grid", "water.presett=[1]", *FLAGS,
                 "--out", str(out)]) == 2
    assert "water.presett" in capsys.readouterr().err and not out.exists()
    assert main(["sweep", "still_water", "--grid", 'water.preset=["coastal","mud"]', *FLAGS,
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "water.preset" in err and "mud" in err and not out.exists()
    with pytest.raises(SystemExit):
        main(["sweep", "--grid", "duration_s=3", "--out", str(out)])  # not an array
    assert "TOML array" in capsys.readouterr().err


def test_a_sweep_file_is_one_study_under_version_control(tmp_path):
    study = tmp_path / "study.toml"
    study.write_text('name = "study"\nduration_s = 1.0\n[transmitter.drift]\nkind = "none"\n'
                     '[sweep]\ngrid = { "receiver.initial_pan_deg" = [2.0, 6.0] }\n'
                     'seeds = "0-1"\ncontrollers = ["p"]\n')
    out = tmp_path / "s"
    assert main(["sweep", str(study), "--out", str(out), "--jobs", "1"]) == 0
    rows = _rows(out / "summary.csv")
    assert [(r["receiver.initial_pan_deg"], r["controller"], r["seed"]) for r in rows] == [
        ("2", "p", "0"), ("2", "p", "1"), ("6", "p", "0"), ("6", "p", "1")]
    study.write_text(study.read_text().replace('controllers = ["p"]', 'controllers = ["mpc"]'))
    assert main(["sweep", str(study), "--out", str(tmp_path / "t")]) == 2


def test_resume_runs_only_what_is_missing_or_incomplete(tmp_path, capsys):
    out = tmp_path / "r"
    args = ["sweep", "still_water", "--grid", "receiver.initial_pan_deg=[3.0,5.0]", *FLAGS,
            "--out", str(out)]
    assert main(args) == 0
    runs = sorted(p.parent for p in out.rglob("metrics.json"))
    assert len(runs) == 8
    gone, partial, kept = runs[0], runs[1], runs[2]
    (gone / "metrics.json").unlink()
    values = json.loads((partial / "metrics.json").read_text())
    (partial / "metrics.json").write_text(json.dumps(values | {"complete": False}))
    before = (kept / "metrics.json").stat().st_mtime_ns
    assert main(args) == 2  # a used folder is refused without --resume
    capsys.readouterr()
    assert main([*args, "--resume"]) == 0
    assert "2 to run" in capsys.readouterr().err
    assert (kept / "metrics.json").stat().st_mtime_ns == before  # finished runs untouched
    assert json.loads((gone / "metrics.json").read_text())["complete"] is True
    assert json.loads((partial / "metrics.json").read_text())["complete"] is True
    assert len(_rows(out / "summary.csv")) == 8
    assert main([*args[:-2], "--seeds", "0-2", "--out", str(out), "--resume"]) == 2  # other plan


def test_plot_redraws_a_sweep(swept, capsys):
    target = swept / "plots" / "metrics_vs_transmitter.position_m.png"
    os.utime(target, (0, 0))
    assert main(["plot", str(swept)]) == 0
    assert target.stat().st_mtime > 0 and str(target) in capsys.readouterr().out


def test_the_ray_engine_writes_the_same_run_folders(swept, tmp_path):
    pytest.importorskip("ray")
    out = tmp_path / "ray"
    assert main(["sweep", "still_water", *GRID, *FLAGS, "--out", str(out),
                 "--engine", "ray"]) == 0
    local = sorted(p.relative_to(swept) for p in swept.rglob("trace.csv"))
    assert local == sorted(p.relative_to(out) for p in out.rglob("trace.csv"))
    for rel in local:
        for name in ("trace.csv", "scenario.toml"):
            mine, theirs = out / rel.parent / name, swept / rel.parent / name
            assert mine.read_bytes() == theirs.read_bytes()
        a = json.loads((out / rel.parent / "metrics.json").read_text())
        b = json.loads((swept / rel.parent / "metrics.json").read_text())
        timing = {"wall_time_s", "realtime_factor"}
        assert {k: v for k, v in a.items() if k not in timing} == {
            k: v for k, v in b.items() if k not in timing}


def test_the_summary_is_also_parquet_when_pyarrow_is_installed(swept):
    pq = pytest.importorskip("pyarrow.parquet")
    table = pq.read_table(swept / "summary.parquet").to_pydict()
    rows = _rows(swept / "summary.csv")
    assert table["water.preset"] == [r["water.preset"] for r in rows]
    assert table["seed"] == [int(r["seed"]) for r in rows]
    assert table["rmse_phi_deg"] == pytest.approx([float(r["rmse_phi_deg"]) for r in rows])
