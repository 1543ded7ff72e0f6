"""Parameter grids: run folders named by grid point, summaries with a column per key, sweep
files, resumable sweeps, plots of results, and the same folders on the Ray engine."""

import csv
import io
import json
import os

import pytest
from helpers import import_root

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
    assert summary.count("| clear_ocean | 6,0,2 | lqr | paper | 2 |") == 1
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


def test_resume_from_the_folder_alone_runs_its_saved_plan(tmp_path, capsys):
    out = tmp_path / "r"
    study = tmp_path / "study.toml"  # gone once started: the folder's plan is all there is
    study.write_text('name = "study"\nduration_s = 1.0\n[transmitter.drift]\nkind = "none"\n')
    assert main(["sweep", str(study), "--grid", "receiver.initial_pan_deg=[3.0,5.0]",
                 "--seeds", "0-1", "--controllers", "p", "--jobs", "2", "--out", str(out)]) == 0
    study.unlink()
    runs = sorted(p.parent for p in out.rglob("metrics.json"))
    (runs[1] / "metrics.json").unlink()
    kept = runs[0] / "metrics.json"
    before = kept.stat().st_mtime_ns
    capsys.readouterr()
    for contradiction in (["--seeds", "0-2"], ["--controllers", "lqr"], ["--duration-s", "2"],
                          ["--grid", "receiver.initial_pan_deg=[3.0]"],
                          ["--grid", "water.preset=[\"coastal\"]"]):
        assert main(["sweep", "--out", str(out), "--resume", *contradiction]) == 2
        err = capsys.readouterr().err
        assert f"{out / 'sweep.json'}: --resume: {contradiction[0]}" in err, err
        assert "contradicts the sweep's plan" in err and "Traceback" not in err
    assert len(list(out.rglob("metrics.json"))) == 3  # nothing ran
    assert main(["sweep", "--out", str(out), "--resume", "--seeds", "0,1", "--jobs", "1"]) == 0
    assert "3 of 4 runs finished already, 1 to run" in capsys.readouterr().err
    assert kept.stat().st_mtime_ns == before
    rows = _rows(out / "summary.csv")
    assert [(r["receiver.initial_pan_deg"], r["seed"], r["complete"]) for r in rows] == [
        ("3", "0", "true"), ("3", "1", "true"), ("5", "0", "true"), ("5", "1", "true")]
    # The resumed run is the one the first attempt would have made, bit for bit.
    again = tmp_path / "again"
    assert main(["run", str(runs[1] / "scenario.toml"), "--out", str(again)]) == 0
    assert (again / "trace.csv").read_bytes() == (runs[1] / "trace.csv").read_bytes()
    assert main(["sweep", "--out", str(tmp_path / "none"), "--resume"]) == 2
    assert "expected a sweep folder with sweep.json" in capsys.readouterr().err


def test_text_grid_keys_get_bar_charts_and_the_closing_line_lists_every_file(swept, tmp_path,
                                                                            capsys):
    bars = swept / "plots" / "metrics_by_water.preset.png"
    assert bars.stat().st_size > 10_000
    os.utime(bars, (0, 0))
    assert main(["plot", str(swept)]) == 0
    assert str(bars) in capsys.readouterr().out and bars.stat().st_mtime > 0
    out = tmp_path / "text"
    assert main(["sweep", "still_water", "--grid", 'water.preset=["coastal","clear_ocean"]',
                 "--seeds", "0", "--controllers", "p", "--duration-s", "1", "--jobs", "2",
                 "--out", str(out)]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    listed = last.split("; wrote ")[1].split(", ")
    expected = ["sweep.json", "summary.csv", "summary.md", "plots/metrics_by_water.preset.png"]
    try:
        import pyarrow  # noqa: F401
        expected.insert(3, "summary.parquet")
    except ImportError:
        pass
    assert listed == expected
    written = {str(p.relative_to(out)) for p in out.iterdir() if p.is_file()}
    written |= {str(p.relative_to(out)) for p in (out / "plots").iterdir()}
    assert written == set(listed)


def test_a_sweep_without_a_grid_plots_its_controllers(tmp_path, capsys):
    out = tmp_path / "plain"
    assert main(["sweep", "still_water", "--seeds", "0", "--controllers", "lqr,p",
                 "--duration-s", "1", "--jobs", "2", "--out", str(out)]) == 0
    capsys.readouterr()
    assert main(["plot", str(out)]) == 0
    assert capsys.readouterr().out.split() == [str(out / "plots" / "metrics_by_controller.png")]


def test_a_sweep_of_one_controller_without_a_grid_draws_nothing_and_imports_no_matplotlib(
        tmp_path):
    """One controller's figure would be a bar a panel, its mean ± std summary.md's line:
    the sweep writes its summary without importing matplotlib, and ``plot`` says why there
    is nothing to draw."""
    import subprocess
    import sys

    out = tmp_path / "one"
    code = ("import sys\nfrom uwoc_mj.cli import main\n"
            f"assert main(['sweep', 'still_water', '--seeds', '0-1', '--controllers', 'none', "
            f"'--duration-s', '0.3', '--jobs', '1', '--out', r'{out}']) == 0\n"
            "print('heavy:', *sorted(m for m in sys.modules if m.split('.')[0] in "
            "('matplotlib', 'pandas')))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=tmp_path, check=True,
                          env={"PYTHONPATH": import_root(), "PATH": "/usr/bin:/bin"})
    assert done.stdout.strip().splitlines()[-1] == "heavy:"  # nor pandas, for the parquet
    assert (out / "summary.md").is_file() and not (out / "plots").exists()
    assert main(["plot", str(out)]) == 2


def test_the_summarys_parquet_table_is_what_pyarrow_infers_from_the_columns():
    """Read back from CSV by Arrow's reader (no pandas import), the table has pa.table's
    schema and values: NaN stays NaN, None a null (among floats or booleans), text keeps its
    commas and quotes; a
    column it cannot carry (arrays, None in text) is left to pa.table."""
    pa = pytest.importorskip("pyarrow")
    from uwoc_mj.sweep import _arrow_table

    columns = {"water.preset": ["coastal", 'a, "b"', "clear_ocean"],
               "controller": ["lqr", "p", "lqr"], "seed": [0, 4294967295, 7],
               "rmse_phi_deg": [0.1 + 0.2, float("nan"), None],
               "snr_db": [float("inf"), -1e-300, 5e-324], "mixed": [1, 2.5, None],
               "settling_time_s": [None, None, None], "complete": [True, False, True],
               "check_feasible": [True, None, False]}
    arrays = dict(columns, **{"transmitter.position_m": [[3.0, 0.0, 2.0]] * 3})
    gaps = dict(columns, controller=["lqr", None, "p"])
    for case in (columns, arrays, gaps):
        table, expected = _arrow_table(pa, case), pa.table(case)
        assert table.schema == expected.schema
        for name in case:  # repr: NaN equals NaN
            got, want = table.column(name).to_pylist(), expected.column(name).to_pylist()
            assert [repr(v) for v in got] == [repr(v) for v in want], name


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


def test_bars_keep_the_grids_order_of_text_values(swept, monkeypatch):
    from uwoc_mj.outputs import sweep_plots

    drawn = {}

    def keep(fig, path):
        drawn[path.name] = [t.get_text() for t in fig.axes[-1].get_xticklabels()]
        sweep_plots._pyplot().close(fig)
        return path

    monkeypatch.setattr(sweep_plots, "_save", keep)
    sweep_plots.plot_sweep(swept)
    assert drawn["metrics_by_water.preset.png"] == ["coastal", "clear_ocean"]  # not sorted


def _no_run_may_be_built(monkeypatch):
    """Building a run's scenario (its grid point, then its seed and controller) fails."""
    from uwoc_mj import sweep

    def built(*args, **kwargs):
        raise AssertionError("a run was built before the sweep's size was checked")

    def overridden(*args, **kwargs):
        if "controller" in kwargs:  # one run's; the file's --duration-s has none
            built()
        return real(*args, **kwargs)

    real = sweep.with_overrides
    monkeypatch.setattr(sweep, "with_dotted", built)
    monkeypatch.setattr(sweep, "with_overrides", overridden)


def test_a_sweep_too_large_is_refused_from_its_count_before_any_run_is_built(
        tmp_path, capsys, monkeypatch):
    _no_run_may_be_built(monkeypatch)
    values = json.dumps(list(range(1, 101)))
    assert main(["sweep", "--grid", f"receiver.initial_pan_deg={values}", "--grid",
                 "duration_s=[1.0,2.0,3.0]", "--seeds", "0-19", "--controllers", "lqr,p",
                 "--out", str(tmp_path / "big")]) == 2
    err = capsys.readouterr().err
    assert ("the sweep would make 12000 runs (100 receiver.initial_pan_deg x 3 duration_s x "
            "20 seeds x 2 controllers); expected at most 10000") in err, err
    assert not (tmp_path / "big").exists()


def test_resume_refuses_a_saved_plan_too_large_before_any_run_is_built(
        tmp_path, capsys, monkeypatch):
    out = tmp_path / "r"
    assert main(["sweep", "still_water", "--seeds", "0", "--controllers", "none",
                 "--duration-s", "0.5", "--jobs", "1", "--out", str(out)]) == 0
    plan = json.loads((out / "sweep.json").read_text())
    (out / "sweep.json").write_text(json.dumps(plan | {"seeds": list(range(200_000))}))
    _no_run_may_be_built(monkeypatch)
    capsys.readouterr()
    assert main(["sweep", "--out", str(out), "--resume"]) == 2
    assert "the sweep would make 200000 runs" in capsys.readouterr().err


def test_summaries_order_numeric_grid_values_by_value(tmp_path):
    out = tmp_path / "s"
    assert main(["sweep", "still_water", "--grid", "receiver.initial_pan_deg=[12,4,16,8]",
                 "--seeds", "0", "--controllers", "none", "--duration-s", "0.5", "--jobs", "2",
                 "--out", str(out)]) == 0
    assert [r["receiver.initial_pan_deg"] for r in _rows(out / "summary.csv")] == [
        "4", "8", "12", "16"]
    table = [line.split("|")[1].strip() for line in
             (out / "summary.md").read_text().splitlines() if line.startswith("| ")][1:]
    assert table == ["4", "8", "12", "16"]


def test_summary_csv_has_every_number_of_a_duplex_runs_metrics(tmp_path):
    out = tmp_path / "s"
    assert main(["sweep", "duplex", "--seeds", "0", "--controllers", "lqr", "--duration-s",
                 "1", "--jobs", "1", "--out", str(out)]) == 0
    metrics = json.loads((out / "lqr-seed0" / "metrics.json").read_text())
    row, = _rows(out / "summary.csv")
    numbers = {k for k, v in metrics.items() if v is None or (
        isinstance(v, (int, float)) and not isinstance(v, bool))}
    assert {"uplink_rmse_phi_deg", "both_up_fraction", "down_blocked_fraction",
            "rmse_tx_pointing_deg"} <= numbers
    assert numbers <= set(row), sorted(numbers - set(row))
    for key in numbers - {"seed"}:
        assert row[key] == ("" if metrics[key] is None else str(metrics[key])), key


def test_the_summary_takes_no_column_for_a_name_that_is_text_in_some_run(tmp_path):
    # A run stopped before its first row says null where the others name a state.
    from uwoc_mj.sweep import SUMMARY_METRICS, _write_parquet, summary_metrics

    results = [{"controller": "lqr", "seed": 0, "complete": True, "rmse_phi_deg": 1.5,
                "final_lock_state": "tracking", "uplink_snr_db": 12.0},
               {"controller": "lqr", "seed": 1, "complete": False, "rmse_phi_deg": None,
                "final_lock_state": None, "uplink_snr_db": None}]
    names = summary_metrics(results)
    assert names == [*SUMMARY_METRICS, "uplink_snr_db"]
    pq = pytest.importorskip("pyarrow.parquet")
    _write_parquet(tmp_path / "summary.parquet", [], results, lambda r: (), names)
    table = pq.read_table(tmp_path / "summary.parquet").to_pydict()
    assert table["uplink_snr_db"] == [12.0, None] and "final_lock_state" not in table


def test_a_sweep_file_with_too_many_seeds_is_refused_in_a_short_message(tmp_path, capsys):
    study = tmp_path / "study.toml"
    study.write_text(f"[sweep]\nseeds = {list(range(100_000))}\n")
    assert main(["sweep", str(study), "--out", str(tmp_path / "s")]) == 2
    err = capsys.readouterr().err
    assert "sweep.seeds: expected" in err and "at most 10000 of them, got [0, 1, 2" in err
    assert len(err) < 600, len(err)


def test_a_sweep_stopped_before_a_grid_point_runs_leaves_no_folder_for_it(tmp_path,
                                                                          monkeypatch):
    from concurrent.futures import ProcessPoolExecutor

    from uwoc_mj import runner
    from uwoc_mj import scenario as sc
    from uwoc_mj.sweep import run_sweep

    real, submitted = ProcessPoolExecutor.submit, []

    def submit(self, *args, **kwargs):  # Ctrl-C as the second run is queued
        if submitted:
            raise KeyboardInterrupt()
        submitted.append(args)
        return real(self, *args, **kwargs)

    monkeypatch.setattr(ProcessPoolExecutor, "submit", submit)
    out = tmp_path / "s"
    s = sc.with_overrides(sc.Scenario(), duration_s=0.5)
    with pytest.raises(runner.Interrupted) as stopped:
        run_sweep(s, out, [0], ["none"], 1, "<test>", grid={"receiver.initial_pan_deg": [3, 5]},
                  stream=io.StringIO())
    assert not (out / "receiver.initial_pan_deg=5").exists()
    # ... and the message and summary.md name the runs the stop cancelled before they
    # started (no folder of either: the first was queued, not run), which they left out
    # (fresh11)
    assert not [f for f in out.iterdir() if f.is_dir()]
    assert "0 of 2 runs finished, 0 partial (\"complete\": false), 2 not started" in str(
        stopped.value)
    assert ("Not started (the stop came first; `--resume` runs them): "
            "receiver.initial_pan_deg=3/none-seed0, receiver.initial_pan_deg=5/none-seed0"
            ) in (out / "summary.md").read_text()


def test_a_grid_of_a_controllers_own_key_sits_beside_the_swept_controller_kind():
    """default.toml closes the loop with lqr; a study of pi's gain names it with --controllers
    pi, and each run is pi with the point's kp (not a refusal for lqr's missing kp)."""
    from uwoc_mj import scenario, sweep
    from uwoc_mj.errors import UserInputError
    from uwoc_mj.resources import find_scenario

    base = scenario.load(find_scenario("default"))
    plans = sweep.plan_sweep(base, {"controller.kp": [0.1, 0.3]}, [0], ["pi"], "study")
    assert [(p["controller"], p["scenario"].controller.kp) for p in plans] == [
        ("pi", 0.1), ("pi", 0.3)]
    with pytest.raises(UserInputError, match='got it with controller.kind = "p"'):
        sweep.plan_sweep(base, {"controller.r": [100.0]}, [0], ["lqr", "p"], "study")


def test_a_study_file_is_checked_and_run_as_its_scenario(tmp_path, capsys):
    """`uwoc-mj check study.toml` before `uwoc-mj sweep study.toml`: the scenario is
    checked and its [sweep] table validated and left to the sweep (it was refused as
    "sweep: unknown key; did you mean 'seed'?")."""
    study = tmp_path / "study.toml"
    study.write_text('name = "study"\nduration_s = 1.0\n'
                     '[sweep]\ngrid = { "receiver.initial_pan_deg" = [2.0, 6.0] }\n')
    assert main(["check", str(study), "--no-motion"]) == 0
    assert main(["run", str(study), "--out", str(tmp_path / "r")]) == 0
    assert "[sweep]" not in (tmp_path / "r" / "scenario.toml").read_text()
    capsys.readouterr()
    study.write_text(study.read_text().replace("grid =", "gird ="))
    assert main(["check", str(study)]) == 2
    assert "sweep.gird: unknown key" in capsys.readouterr().err


def test_a_reversed_seed_range_is_refused_saying_it_is_reversed(tmp_path, capsys):
    """"5-1" was refused with the expected form only, not with what was wrong with it."""
    study = tmp_path / "study.toml"
    study.write_text('[sweep]\nseeds = "5-1"\n')
    assert main(["sweep", str(study), "--out", str(tmp_path / "s")]) == 2
    err = capsys.readouterr().err
    assert (f"{study}: sweep.seeds: expected \"0-4\" or an array of integer seeds 0 to "
            "2^32-1, at most 10000 of them, got '5-1': the range 5-1 is reversed (5 > 1): "
            "expected the first seed first, 1-5") in err
    with pytest.raises(SystemExit) as stop:
        main(["sweep", "still_water", "--seeds", "0,9-3", "--out", str(tmp_path / "s")])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert ("argument --seeds: expected seeds like 0-4 or 0,3,7 (integers 0 to 2^32-1, at most "
            "10000 of them), got '0,9-3': the range 9-3 is reversed (9 > 3): expected the "
            "first seed first, 3-9") in err
    assert "Traceback" not in err and not (tmp_path / "s").exists()


def _bar_extents(fig):
    """Per panel (its y label): the (x, bottom, top) of every error bar drawn, read back from
    matplotlib's artists (the ErrorbarContainers: ax.errorbar's, and ax.bar's yerr's)."""
    from matplotlib.container import ErrorbarContainer

    out = {}
    for ax in fig.axes:
        spans = []
        for container in ax.containers:
            if not isinstance(container, ErrorbarContainer):
                continue
            for collection in container.lines[2]:
                for (x0, y0), (_, y1) in collection.get_segments():
                    spans.append((round(float(x0), 6), min(y0, y1), max(y0, y1)))
        out[ax.get_ylabel()] = sorted(spans)
    return out


def test_sweep_error_bars_span_the_seeds_values_and_never_cross_a_bound(tmp_path, monkeypatch):
    """Three seeds, two held and one lost: mean ± std would draw a pointing loss below 0 dB, an
    in-view fraction above 1 and a throughput below 0; the bars are the seeds' min to max."""
    from uwoc_mj.outputs import sweep_plots

    grid = {"water.preset": ["coastal", "clear_ocean"], "transmitter.position_m": [4.0, 6.0]}
    (tmp_path / "sweep.json").write_text(json.dumps({"grid": grid}))
    metrics = ["rmse_phi_deg", "in_view_fraction", "link_up_fraction",
               "mean_pointing_loss_db", "throughput_bps"]
    held, lost = [0.2, 1.0, 1.0, 0.0, 1e6], [40.0, 0.1, 0.0, 30.0, 0.0]
    with (tmp_path / "summary.csv").open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["controller", "seed", *grid, *metrics, "complete"])
        for preset in grid["water.preset"]:
            for x in grid["transmitter.position_m"]:
                for seed, values in enumerate([held, held, lost]):
                    writer.writerow(["lqr", seed, preset, x, *values, "true"])
    drawn = {}

    def keep(fig, path):
        drawn[path.name] = (_bar_extents(fig), fig._suptitle.get_text())
        sweep_plots._pyplot().close(fig)
        return path

    monkeypatch.setattr(sweep_plots, "_save", keep)
    sweep_plots.plot_sweep(tmp_path)
    assert set(drawn) == {"metrics_vs_transmitter.position_m.png",
                          "metrics_by_water.preset.png"}
    for name, (extents, title) in drawn.items():
        for (metric, _, scale), (low, high) in zip(
                sweep_plots.PANELS, zip(held, lost, strict=True), strict=True):
            spans = extents[{p[0]: p[1] for p in sweep_plots.PANELS}[metric]]
            assert len(spans) == 4, (name, metric)  # 2 values x 2 of the other key
            for _, bottom, top in spans:
                assert bottom == pytest.approx(min(low, high) * scale, abs=1e-12), (name, metric)
                assert top == pytest.approx(max(low, high) * scale, abs=1e-12), (name, metric)
        assert "min to max" in title and "std" not in title, name
