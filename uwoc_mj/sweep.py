"""``uwoc-mj sweep``: one scenario over a grid of keys, seeds and controllers.

The runs are the cross product of every grid key's values (``--grid water.preset=["coastal",
"clear_ocean"]``, any dotted scenario key, each value checked like a file's before anything
runs) with the seeds and controllers. Each is an ordinary run folder, what ``uwoc-mj run``
writes for that resolved scenario, named by its grid point:
``DIR/water.preset=coastal/transmitter.position_m=3,0,2/lqr-seed0/`` (``DIR/lqr-seed0/``
without a grid), so any of them can be plotted or rendered later. ``DIR/sweep.json`` records
the plan; ``DIR/summary.csv`` has one row per run (a column per grid key, the controller, the
seed, every summary metric, and what the link-design check at the run's head said:
``check_feasible``, ``check`` and ``check_verdicts``, ``verdicts.table_cells``);
``DIR/summary.md`` the mean and spread per grid point and controller,
and the check's verdicts with the runs they were said of (and ``DIR/summary.parquet``, the
csv's rows typed, when pyarrow is installed);
``DIR/plots/`` the main metrics against each grid key (lines for numbers, bars for text).

``--resume`` re-runs only the runs whose folders are missing, incomplete or inconsistent
(:func:`_finished`); the finished ones are not touched. Engines: local processes (not
threads: MuJoCo's control callback is process-wide), or Ray (``api/ray_engine.py``), which
gives the same run folders.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import multiprocessing
import os
import signal
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

from uwoc_mj import runner
from uwoc_mj.errors import (
    STOPS_PENDING,
    Failed,
    KindFailed,
    OutputFailed,
    PhysicsUnstable,
    Terminated,
    UserInputError,
    raise_pending_stop,
    stop_kind,
    why_write_failed,
)
from uwoc_mj.outputs import rundir, verdicts
from uwoc_mj.scenario import (
    Scenario,
    check_replayable,
    dumps,
    tilt_stop_crossing,
    to_dict,
    warn_tilt_stop_crossing,
    with_dotted,
    with_overrides,
)
from uwoc_mj.sim.trace import BASE_COLUMNS, TRACE_COLUMNS

#: trace.csv's headers: without a transceiver on the transmitter, and with one.
WRITTEN_HEADERS = (",".join(c.name for c in BASE_COLUMNS), ",".join(TRACE_COLUMNS))

#: summary.csv's first metric columns (besides controller and seed), from metrics.json; every
#: other number in the runs' metrics.json follows them (:func:`summary_metrics`).
SUMMARY_METRICS = ("rmse_phi_deg", "rmse_phi_second_half_deg", "max_abs_phi_deg",
                   "estimation_rmse_phi_deg", "settling_time_s", "in_view_fraction",
                   "view_loss_count", "link_up_fraction", "saturated_fraction", "mean_v_d",
                   "snr_db", "ber", "mean_received_power_dbm", "mean_pointing_loss_db",
                   "throughput_bps",
                   "control_effort", "wall_time_s", "both_up_fraction", "rmse_pointing_deg")


# --------------------------------------------------------------------------- workers
# A worker ignores SIGINT (the terminal sends Ctrl-C to every process of the group; the
# parent decides) and turns SIGTERM into Terminated while a run is under way, so a run it
# stops keeps its rows like an interrupted `uwoc-mj run`. Once the shared stop event is
# set, a worker starts no more runs.

_stop = None
_running = False
#: The worker's compiled world and its ``world_key``: runs that differ only in seed or
#: controller (most of a sweep) reuse it, as the Ray engine's workers do.
_world = None
_world_key = None


def _init_worker(stop) -> None:
    global _stop
    _stop = stop
    from uwoc_mj.config import load_plugins

    load_plugins()  # before a run's scenario, which may hold a plugin's kinds, is unpickled
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _terminate_run)


def _terminate_run(signum, frame) -> None:
    if _running:
        raise Terminated()


def _one(scenario: Scenario, folder: str, head_check=None) -> dict | None:
    """Run one combination; its metrics (``complete`` false if stopped), or None if it was
    never started (the sweep was being stopped). ``head_check(scenario, world)``: the
    link-design check's record the run keeps (:func:`run_sweep`)."""
    global _running, _world, _world_key
    if _stop is not None and _stop.is_set():
        return None
    from uwoc_mj.sim.world import World, world_key

    _running = True
    try:
        key = world_key(scenario)
        if key != _world_key:
            _world, _world_key = None, None  # a failed build leaves no stale world
            _world, _world_key = World(scenario), key
        check = None if head_check is None else head_check(scenario, _world)
        values, _ = runner.run_scenario(scenario, Path(folder), world=_world, check=check)
        return values
    except (KeyboardInterrupt, PhysicsUnstable):
        return _partial_metrics(Path(folder))
    except KindFailed as error:  # the rows it kept travel with it (pickled with the error)
        error.partial = _partial_metrics(Path(folder))
        raise
    finally:
        _running = False


def _partial_metrics(folder: Path) -> dict | None:
    try:
        return json.loads((folder / "metrics.json").read_text())
    except (OSError, ValueError, RecursionError):  # RecursionError: nested past any metric
        return None


def load_sweep_file(path: Path, seed: int | None = None,
                    duration_s: float | None = None) -> tuple[Scenario, dict]:
    """A scenario file with an optional ``[sweep]`` table (``grid``: {dotted key: array},
    ``seeds``: "0-4" or an array, ``controllers``: an array): the scenario and the sweep's
    spec, every value checked (UserInputError naming the file and the key)."""
    from uwoc_mj.scenario import from_dict, read_table

    table = read_table(path)
    spec_table = table.pop("sweep", {})
    scenario = from_dict(table, str(path))
    check_replayable(scenario, str(path))
    scenario = with_overrides(scenario, seed=seed, duration_s=duration_s, where=str(path))
    spec = {"grid": {}, "seeds": list(range(5)), "controllers": ["lqr", "p"]}
    if not isinstance(spec_table, dict):
        raise UserInputError(f"{path}: sweep: expected a table")
    for key, value in spec_table.items():
        if key == "grid":
            if not isinstance(value, dict):
                raise UserInputError(f"{path}: sweep.grid: expected a table of non-empty "
                                     "arrays, e.g. grid = {\"water.preset\" = [\"coastal\"]}")
            for grid_key, values in value.items():
                check_grid_key(grid_key, f"{path}: sweep.grid.{grid_key}")
                if not (isinstance(values, list) and values):
                    raise UserInputError(
                        f"{path}: sweep.grid.{grid_key}: expected a non-empty array of its "
                        f"values, e.g. \"{grid_key}\" = [...], got {_shown(values)}")
            spec["grid"] = dict(value)
        elif key == "seeds":
            exact = isinstance(value, str) or (isinstance(value, list) and all(
                (isinstance(v, int) and not isinstance(v, bool))
                or (isinstance(v, float) and v.is_integer()) for v in value))  # 2.0 is 2
            try:
                if not exact:
                    raise ValueError(value)
                spec["seeds"] = parse_seeds(value if isinstance(value, str)
                                            else ",".join(str(int(v)) for v in value))
            except ValueError as error:
                reversed_range = f": {error}" if isinstance(error, ReversedSeedRange) else ""
                raise UserInputError(f"{path}: sweep.seeds: expected \"0-4\" or an array of "
                                     f"integer seeds 0 to 2^32-1, at most {MAX_RUNS} of them, "
                                     f"got {_shown(value)}{reversed_range}") from None
        elif key == "controllers":
            from uwoc_mj.tracking.control import CONTROLLERS

            if not isinstance(value, list) or not value or any(
                    v not in CONTROLLERS for v in value):
                raise UserInputError(f"{path}: sweep.controllers: expected an array of "
                                     f"{', '.join(CONTROLLERS.names())}, got {_shown(value)}")
            spec["controllers"] = list(dict.fromkeys(value))
        else:
            raise UserInputError(f"{path}: sweep.{key}: unknown key (grid, seeds, controllers)")
    return scenario, spec


def load_study(path: Path) -> Scenario:
    """A study file's scenario (what ``uwoc-mj run`` and ``check`` read of it), with its
    ``[sweep]`` table checked as the sweep will apply it: its grid point by point beside each
    controller (one seed stands for all), so a key or value the sweep would refuse is refused
    here."""
    loaded, spec = load_sweep_file(path)
    plan_sweep(loaded, spec["grid"], spec["seeds"][:1], spec["controllers"],
               where=f"{path} (sweep)", grid_label="sweep.grid")
    return loaded


#: Keys a grid cannot sweep, with the flag (and [sweep] key) that does.
_NOT_GRID_KEYS = {"seed": "--seeds (or seeds in the file's [sweep])",
                  "controller.kind": "--controllers (or controllers in the file's [sweep])"}


def check_grid_key(key: str, where: str) -> None:
    """Refuse a grid key that the sweep sets itself for every run (the seed, the controller's
    kind): a grid over it would be overridden, giving identical runs."""
    if key in _NOT_GRID_KEYS:
        raise UserInputError(f"{where}: expected a scenario key other than {key}; the sweep "
                             f"sets it for every run from {_NOT_GRID_KEYS[key]}")


def grid_points(grid: dict[str, list]) -> list[dict]:
    """The cross product of the grid's values: one {key: value} per point, in key order."""
    points = [{}]
    for key, values in grid.items():
        points = [point | {key: value} for point in points for value in values]
    return points


def _text(value) -> str:
    """A grid value as written in folder names and summary.csv (arrays comma-joined)."""
    if isinstance(value, (list, tuple)):
        return ",".join(_text(v) for v in value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        short = f"{value:g}"  # 2.0 -> "2", 0.25 -> "0.25"; repr where that loses digits
        return short if float(short) == value else repr(value)
    return str(value)


def _component(key: str, value) -> str:
    """One safe path component for a grid point's key and value."""
    text = "".join(c if c.isalnum() or c in "._,+-=" else "_" for c in f"{key}={_text(value)}")
    return text[:120]


def plan_sweep(scenario: Scenario, grid: dict[str, list], seeds: list[int],
               controllers: list[str], where: str, points: list[dict] | None = None,
               grid_label: str = "--grid") -> list[dict]:
    """Every run of the sweep, each with its resolved scenario, checked before anything runs:
    a bad grid key or value raises UserInputError naming them (after ``grid_label``, where
    the user wrote the grid: ``--grid`` flags, or ``sweep.grid`` in the file). Too many runs
    are refused first, from the count alone, before any is built. ``points`` (each a
    {key: value} of the grid's keys) replaces the grid's cross product: the envelope's
    refinement."""
    seeds, controllers = list(dict.fromkeys(seeds)), list(dict.fromkeys(controllers))
    count = math.prod(len(values) for values in grid.values()) * len(seeds) * len(controllers)
    if count > MAX_RUNS:
        sizes = " x ".join([*(f"{len(v)} {k}" for k, v in grid.items()),
                            f"{len(seeds)} seeds", f"{len(controllers)} controllers"])
        raise UserInputError(f"{where}: the sweep would make {count} runs ({sizes}); expected "
                             f"at most {MAX_RUNS} (fewer grid values, seeds or controllers)")
    _check_distinct_folders(grid, where, grid_label)
    plans = []
    # A point the user listed as --grid values, or one the envelope placed (its --x and --y).
    label = grid_label if points is None else "point"
    for point in grid_points(grid) if points is None else points:
        folder = Path(*[_component(k, v) for k, v in point.items()]) if point else Path()
        for kind in controllers:
            # The point's keys sit beside the run's controller kind, not the file's: a grid
            # of controller.kp with --controllers pi is pi's gain even if the file says lqr.
            base = with_dotted(scenario, {"controller.kind": kind} | point,
                               where=f"{where}: {label} {_describe(point)}")
            for seed in seeds:
                s = with_overrides(base, seed=seed, controller=kind, where=where)
                plans.append({"point": point, "controller": kind, "seed": seed,
                              "scenario": s, "folder": folder / f"{kind}-seed{seed}"})
    return plans


def _warn_tilt_stops(plans: list[dict], where: str, stream, label: str) -> None:
    """``scenario.warn_tilt_stop_crossing`` (the run's warning) for the sweep's points, before
    any runs: the first point whose path carries the line of sight past the tilt stops in
    full, then how many more do (the controller and seed do not move the path)."""
    points = list({_describe(p["point"]): p for p in plans}.values())
    crossing = [p for p in points if tilt_stop_crossing(p["scenario"]) is not None]
    if not crossing:
        return
    first = crossing[0]
    named = f"{where}: {label} {_describe(first['point'])}" if first["point"] else where
    warn_tilt_stop_crossing(first["scenario"], named, stream)
    if len(crossing) > 1:
        print(f"warning: {where}: the path crosses the tilt stops at {len(crossing) - 1} more "
              f"of the {len(points)} points too: "
              + "; ".join(_describe(p["point"]) for p in crossing[1:6])
              + (" ..." if len(crossing) > 6 else ""), file=stream)


def _check_distinct_folders(grid: dict[str, list], where: str, label: str = "--grid") -> None:
    """Two values of a grid key that give the same folder name (equal values, 2 and 2.0,
    strings that differ only where a name cannot hold them, values past the name's length)
    would write one run over another: refuse them, naming both."""
    for key, values in grid.items():
        seen: dict[str, object] = {}
        for value in values:
            name = _component(key, value)
            if name in seen:
                first = _shown(seen[name])
                raise UserInputError(
                    f"{where}: {label} {key}: the values {first} and {_shown(value)} give the "
                    f"same run folder {name!r}; expected values that differ in their folder "
                    "names (drop the repeat, or change one)")
            seen[name] = value


def _shown(value) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _describe(point: dict) -> str:
    return " ".join(f"{k}={_text(v)}" for k, v in point.items())


def _finished(folder: Path, plan: dict) -> dict | None:
    """The metrics of ``plan``'s run in ``folder`` if it finished, else None: a folder whose
    files are missing, unreadable or inconsistent (metrics.json not this run's, or not
    complete; scenario.toml not the plan's scenario; trace.csv without the header or the
    rows metrics.json counts) is unfinished, and is run again."""
    values = _partial_metrics(folder)
    if not isinstance(values, dict) or values.get("complete") is not True:
        return None
    expected = {"controller": plan["controller"], "seed": plan["seed"],
                "name": plan["scenario"].name}
    if any(values.get(k) != v for k, v in expected.items()):
        return None
    if not isinstance(values.get("control_steps"), int):
        return None
    try:
        if (folder / "scenario.toml").read_text(encoding="utf-8") != dumps(plan["scenario"]):
            return None
        text = (folder / "trace.csv").read_text(encoding="utf-8")
        columns = rundir.read_trace_csv(folder / "trace.csv")
    except (OSError, UnicodeDecodeError, UserInputError):
        return None
    header = text.split("\n", 1)[0]
    if (header not in WRITTEN_HEADERS or columns["t_s"].size != values["control_steps"]
            or not text.endswith("\n")):
        return None
    return values if _metrics_agree(values, columns, plan["scenario"]) else None


def _metrics_agree(values: dict, columns: dict, scenario: Scenario) -> bool:
    """Are ``values`` (metrics.json) what the metrics of the trace's ``columns`` are? The
    trace is written to the last bit (``%.17g``), so a finished run's metrics come out the
    same; the wall time and the check's record made at the run's head (``"check"``) are the
    things not in the trace, and are taken as stored."""
    from uwoc_mj.outputs import metrics
    from uwoc_mj.sim.trace import COLUMN, Trace

    trace = Trace.empty(columns["t_s"].size)
    trace.rows = columns["t_s"].size
    for name, column in columns.items():
        if name not in COLUMN:
            return False
        trace.data[:, COLUMN[name]] = column
    wall_s, sim_s = values.get("wall_time_s"), values.get("sim_time_s")
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (wall_s, sim_s)):
        return False
    try:
        again = metrics.compute(trace, scenario, float(wall_s), float(sim_s), True)
    except (ValueError, ArithmeticError):
        return False
    stored = {k: v for k, v in values.items() if k != verdicts.KEY}
    return rundir.as_written(again) == stored


def run_sweep(scenario: Scenario, out_dir: Path, seeds: list[int], controllers: list[str],
              jobs: int, where: str, stream=None, grid: dict[str, list] | None = None,
              resume: bool = False, engine: str = "local",
              address: str | None = None, points: list[dict] | None = None,
              grid_label: str = "--grid", head_check=None) -> list[dict]:
    """Run every (grid point, controller, seed) into ``out_dir``; return every run's metrics
    (the finished ones kept from an earlier attempt with ``resume``, too).

    Ctrl-C (or SIGTERM) cancels the queue, stops the running workers (their runs keep their
    rows, ``"complete": false``), writes the summary of the finished and partial runs, then
    raises :class:`runner.Interrupted`. A file that cannot be written (the disk full) stops
    the sweep the same way and raises :class:`OutputFailed`; runs that failed on Ray (their
    worker died twice) are summarised with the rest, then :class:`Failed` is raised. Nothing
    is made in ``out_dir`` before the engine is ready (Ray joined or started).

    ``head_check(scenario, world) -> dict``: the link-design check made at each run's head,
    on its worker's compiled world, whose record the run keeps (metrics.json's ``"check"``,
    summary.csv's ``check_feasible``, ``check`` and ``check_verdicts``, summary.md's verdicts:
    ``outputs/verdicts.py``); the command passes ``design/check.py``'s ``run_record`` (a
    layer above this one), None checks nothing.
    """
    stream = sys.stderr if stream is None else stream  # the current one, not import time's
    grid = grid or {}
    keys = list(grid)
    all_plans = plan_sweep(scenario, grid, seeds, controllers, where, points, grid_label)
    _warn_tilt_stops(all_plans, where, stream, "--grid" if points is None else "point")
    record = {"scenario": to_dict(scenario.resolved()), "grid": grid,
              "seeds": list(dict.fromkeys(seeds)),
              "controllers": list(dict.fromkeys(controllers)),
              GIVEN_KEY: to_dict(scenario), PLUGINS_KEY: _plugins_of(all_plans)} | (
                  {} if points is None else {"points": points})
    if resume:
        _check_resumable(out_dir, record)
        for plan in all_plans:  # before the engine starts, and before anything is removed
            _check_run_paths(out_dir, plan["folder"])
    else:
        check_sweep_dir(out_dir)
    with _engine(engine, jobs, address, out_dir) as session:
        kept: list[dict] = []
        if resume:
            plans = []
            for plan in all_plans:
                done = _finished(out_dir / plan["folder"], plan)
                if done is not None:
                    kept.append(_with_point(done, plan))
                else:
                    _clear_run_folder(out_dir / plan["folder"])
                    plans.append(plan)
            stream.write(f"[sweep] resuming: {len(kept)} of {len(all_plans)} runs finished "
                         f"already, {len(plans)} to run\n")
        else:
            claim_sweep_dir(out_dir)
            plans = all_plans
            rundir.write_atomic(out_dir / "sweep.json", json.dumps(record, indent=2) + "\n")
        results: list[dict] = list(kept)
        failed: list[dict] = []

        def arrived(plan: dict, values: dict, report: bool = True) -> None:
            results.append(_with_point(values, plan))
            if report:
                report_progress(stream, len(results) - len(kept), len(plans), plan, values)

        def note(text: str) -> None:
            stream.write(f"[sweep] {text}\n")
            stream.flush()

        def gave_up(plan: dict, why: str) -> None:
            failed.append(_with_point({"name": scenario.name, "controller": plan["controller"],
                                       "seed": plan["seed"], "complete": False,
                                       "control_steps": 0, "failed": why}, plan))

        try:
            if session is None:
                _run_local(plans, out_dir, jobs, arrived, head_check)
            else:
                session.run(plans, out_dir, arrived, note, gave_up, head_check)
            if STOPS_PENDING:  # one Python swallowed after the last run arrived (errors.py)
                raise_pending_stop()
        except KeyboardInterrupt as error:
            results += failed
            unstarted = _not_started(all_plans, results)
            summary = _summarise(out_dir, results, scenario.name, keys, unstarted)
            partial = sum(not r.get("complete") for r in results)
            raise runner.Interrupted(
                f"{stop_kind(error)}"
                f": {len(results) - partial} of {len(all_plans)} runs finished, {partial} "
                f"partial (\"complete\": false), {len(unstarted)} not started; "
                f"{summary}") from None
        except KindFailed as error:  # a user's kind raised in a run: the sweep stops there
            # on Ray, its RayTaskError (a KindFailed too): the worker's own error inside
            error = getattr(error, "cause", None) if isinstance(
                getattr(error, "cause", None), KindFailed) else error
            results += failed
            unstarted = _not_started(all_plans, results)
            summary = _summarise(out_dir, results, scenario.name, keys, unstarted)
            partial = sum(not r.get("complete") for r in results)
            said, _, frames = str(error).partition("\n")
            raise KindFailed(
                f"{said}\nThe sweep stopped: {len(results) - partial} of {len(all_plans)} runs "
                f"finished, {partial} partial (\"complete\": false), {len(unstarted)} not "
                f"started; {summary}. Once the kind is fixed, the same command with --resume "
                f"runs the rest.\n{frames}", summary=said) from None
        except OutputFailed as error:
            results += failed
            summary = _summarise(out_dir, results, scenario.name, keys)
            finished = sum(bool(r.get("complete")) for r in results)
            raise OutputFailed(
                f"{error}\nThe sweep stopped: {finished} of {len(all_plans)} runs finished "
                f"(their folders are complete); {summary}. Once there is space, the same "
                "command with --resume runs the rest") from None
        results += failed
        try:
            write_summary(out_dir, results, scenario.name, keys)
        except KeyboardInterrupt as error:
            raise runner.Interrupted(
                f"{stop_kind(error)}"
                f": all {len(all_plans) - len(failed)} runs that could finish did (their "
                "folders are complete), but the summary was not finished (each of its "
                "files is whole or absent); the same command with --resume writes it"
            ) from None
        except PlotsNotWritten as error:
            raise OutputFailed(
                f"all {len(all_plans) - len(failed)} runs that could finish did (their "
                f"folders are complete) and the summary is written ({out_dir / 'summary.md'}"
                f"), but its plots could not be ({why_write_failed(error.error, out_dir)}; "
                f"no plot is left half-drawn); uwoc-mj plot {out_dir} draws them again"
            ) from None
        except OSError as error:
            raise OutputFailed(
                f"all {len(all_plans) - len(failed)} runs that could finish did (their "
                "folders are complete), but the summary could not be written "
                f"({why_write_failed(error, out_dir)}; no summary file is left half-written); "
                "the same command with --resume writes it again") from None
        summary = f"summary in {out_dir / 'summary.md'}"
        if failed:
            raise Failed(f"{len(failed)} of {len(all_plans)} runs failed ("
                         + "; ".join(f"{r['folder']}: {r['failed']}" for r in failed[:5])
                         + (", ..." if len(failed) > 5 else "")
                         + f"), the others finished; {summary}; the same command with "
                         "--resume runs the failed ones again")
        return results


@contextlib.contextmanager
def _engine(engine: str, jobs: int, address: str | None, out_dir: Path):
    """None for local processes; for Ray, a session joined (or a local Ray started) now.
    Ctrl-C or SIGTERM while Ray shuts down after the sweep ended raises
    :class:`runner.Interrupted` saying where its summary is."""
    if engine != "ray":
        yield None
        return
    from uwoc_mj.api.ray_engine import connect

    ended = False
    try:
        with connect(jobs, address) as session:
            yield session
            ended = True
    except KeyboardInterrupt as error:
        if not ended:
            raise
        raise runner.Interrupted(f"{error}, after the sweep had ended; summary in "
                                 f"{out_dir / 'summary.md'}") from None


def _not_started(plans: list[dict], results: list[dict]) -> list[str]:
    """The folders of ``plans`` no run of ``results`` (finished, partial or failed) came
    from: the runs a stop cancelled before they started."""
    seen = {r.get("folder") for r in results}
    return [str(p["folder"]) for p in plans if str(p["folder"]) not in seen]


def _summarise(out_dir: Path, results: list[dict], name: str, keys: list[str],
               not_started: list[str] | None = None) -> str:
    """Write the summary; say where it is, or why it could not be written."""
    try:
        write_summary(out_dir, results, name, keys, not_started)
    except PlotsNotWritten as error:
        return (f"summary in {out_dir / 'summary.md'}; its plots could not be written "
                f"({why_write_failed(error.error, out_dir)})")
    except OSError as error:
        return (f"the summary could not be written either ({why_write_failed(error, out_dir)}"
                "; no summary file is left half-written)")
    return f"summary in {out_dir / 'summary.md'}"


def _run_local(plans: list[dict], out_dir: Path, jobs: int, arrived,
               head_check=None) -> None:
    """Run ``plans`` in ``jobs`` processes, calling ``arrived(plan, metrics)`` as each
    finishes. Ctrl-C, SIGTERM or a run's error stops the workers (their runs keep their rows:
    ``arrived(plan, metrics, report=False)``) and propagates."""
    # What every run imports and this process has not: numpy's generators (the named
    # streams) and numpy.ma (np.median's nan check), imported once here before the workers
    # fork rather than again in each of them.
    import numpy.ma  # noqa: F401
    import numpy.random  # noqa: F401

    stop = multiprocessing.get_context().Event()
    pool = ProcessPoolExecutor(max_workers=jobs, initializer=_init_worker, initargs=(stop,))
    futures: dict = {}
    seen: set = set()
    try:
        for plan in plans:  # a run makes its folder (and its grid point's) when it begins
            futures[pool.submit(_one, plan["scenario"], str(out_dir / plan["folder"]),
                                head_check)] = plan
        for future in as_completed(futures):
            if STOPS_PENDING:  # a stop whose raise Python swallowed (errors.py)
                raise_pending_stop()
            seen.add(future)
            try:
                values = future.result()
            except KindFailed as error:  # its partial run is summarised with the rest
                if getattr(error, "partial", None) is not None:
                    arrived(futures[future], error.partial, report=False)
                raise
            if values is not None:
                arrived(futures[future], values)
        pool.shutdown(wait=True)
    except BaseException:
        for future, values in _stop_workers(pool, stop, futures, seen):
            arrived(futures[future], values, report=False)
        raise


def report_progress(stream, done: int, total: int, plan: dict, values: dict) -> None:
    state = "" if values.get("complete") else " (stopped: physics unstable)"
    rms, seen = values.get("rmse_phi_deg"), values.get("in_view_fraction")
    up = values.get("link_up_fraction")
    where = f"{_describe(plan['point'])} " if plan["point"] else ""
    stream.write(f"[sweep] {done}/{total} {where}{plan['controller']} seed {plan['seed']}: "
                 f"RMS phi {_num(rms, '.2f')} deg, in view {_num(seen, '.0%')}, data up "
                 f"{_num(up, '.0%')}{state}\n")
    stream.flush()


def _with_point(values: dict, plan: dict) -> dict:
    """A run's metrics with its grid point (``grid`` as written) and folder attached."""
    return values | {"grid": {k: _text(v) for k, v in plan["point"].items()},
                     "folder": str(plan["folder"])}


def _stored_plan(out_dir: Path) -> dict:
    """DIR/sweep.json, the plan a sweep records when it starts (UserInputError if it is
    missing or damaged)."""
    path = out_dir / "sweep.json"
    try:
        stored = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise UserInputError(f"{out_dir}: --resume: expected a sweep folder with sweep.json "
                             "(start the sweep without --resume)") from None
    except (OSError, ValueError) as error:  # UnicodeDecodeError is a ValueError
        stored = error
    except RecursionError:
        stored = ValueError("it is nested too deeply")
    if not isinstance(stored, dict) or not all(key in stored for key in PLAN_KEYS):
        found = (f"cannot read it ({stored})" if isinstance(stored, BaseException)
                 else f"found {json.dumps(stored)[:40]}")
        raise UserInputError(f"{path}: --resume: expected the sweep's plan, a JSON object "
                             f"with scenario, grid, seeds and controllers; {found} (the sweep "
                             "folder is damaged: start the sweep again in a new --out)")
    return stored


#: What sweep.json records and a resumed sweep must match (the engine and the number of
#: processes are not part of the plan; they do not change the runs).
PLAN_KEYS = ("scenario", "grid", "seeds", "controllers")
#: ... and the scenario as given, before it was resolved, that the runs are planned from
#: (resolving is not undone by loading: the LQR's R written out would be kept as a setting
#: for the LQR in every other controller's runs).
GIVEN_KEY = "scenario_given"


#: ... and the plugins' kinds its runs use (refused on --resume where a plugin is missing).
PLUGINS_KEY = "plugins"


def _plugins_of(plans: list[dict]) -> list[dict]:
    from uwoc_mj.scenario import plugin_kinds

    kinds = {k: None for plan in plans for k in plugin_kinds(plan["scenario"])}
    return [k._asdict() for k in kinds]


def saved_plan(out_dir: Path) -> tuple[Scenario, dict]:
    """The scenario and the spec (grid, seeds, controllers) of the sweep recorded in
    ``out_dir``, checked like a file's: what ``uwoc-mj sweep --out DIR --resume`` runs."""
    from uwoc_mj.scenario import PluginKind, from_dict, require_plugins

    stored = _stored_plan(out_dir)
    where = f"{out_dir / 'sweep.json'}"
    recorded = stored.get(PLUGINS_KEY, [])
    if not isinstance(recorded, list) or not all(
            isinstance(k, dict) and set(k) == set(PluginKind._fields)
            and all(isinstance(v, str) for v in k.values()) for k in recorded):
        raise UserInputError(f"{where}: {PLUGINS_KEY}: expected an array of tables with "
                             f"{', '.join(PluginKind._fields)} (strings)")
    require_plugins([PluginKind(**k) for k in recorded], where)
    if not isinstance(stored.get(GIVEN_KEY), dict):
        raise UserInputError(f"{where}: --resume: this sweep's plan has no {GIVEN_KEY} (an "
                             "older uwoc-mj wrote it); name the scenario it was started with: "
                             f"uwoc-mj sweep SCENARIO --out {out_dir} --resume")
    scenario = from_dict(stored[GIVEN_KEY], f"{where}: {GIVEN_KEY}")
    grid, seeds, controllers = stored["grid"], stored["seeds"], stored["controllers"]
    if not isinstance(grid, dict) or not all(isinstance(v, list) and v for v in grid.values()):
        raise UserInputError(f"{where}: grid: expected a table of non-empty arrays")
    for key in grid:
        check_grid_key(key, f"{where}: grid.{key}")
    if not isinstance(seeds, list) or not seeds or not all(
            isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= MAX_SEED
            for v in seeds):
        raise UserInputError(f"{where}: seeds: expected a non-empty array of integer seeds "
                             "0 to 2^32-1")
    from uwoc_mj.tracking.control import CONTROLLERS

    if not isinstance(controllers, list) or not controllers or not all(
            isinstance(v, str) and v in CONTROLLERS for v in controllers):
        raise UserInputError(f"{where}: controllers: expected a non-empty array of "
                             f"controller kinds ({', '.join(CONTROLLERS.names())})")
    return scenario, {"grid": grid, "seeds": seeds, "controllers": controllers}


def _check_resumable(out_dir: Path, record: dict) -> None:
    stored = _stored_plan(out_dir)
    for key in PLAN_KEYS:
        if json.loads(json.dumps(record[key])) != stored.get(key):
            raise UserInputError(f"{out_dir}: --resume: the {key} differs from the sweep in "
                                 "this folder (resume it as it was started, or use a new --out)")


def _check_run_paths(out_dir: Path, folder: Path) -> None:
    """A resumed sweep's run folder (and each grid folder above it) is a folder or absent,
    and its files are files or absent: anything else in their place is the user's, not the
    sweep's to remove (UserInputError naming it)."""
    path = out_dir
    for part in folder.parts:
        path = path / part
        if path.exists() and not path.is_dir():
            raise UserInputError(f"{path}: --resume: expected a run's folder (or nothing), "
                                 "found a file (move it away, then resume)")
    for name in (*rundir.RUN_FILES, "recording.rrd", "video.mp4"):
        file = out_dir / folder / name
        if file.is_dir() and not file.is_symlink():
            raise UserInputError(f"{file}: --resume: expected a run's file (or nothing), found "
                                 "a folder (move it away, then resume)")


def _clear_run_folder(folder: Path) -> None:
    """Remove what an interrupted run left (its files only), so the run can be done again."""
    if folder.is_dir():
        for name in (*rundir.RUN_FILES, "recording.rrd", "video.mp4"):
            (folder / name).unlink(missing_ok=True)


def _num(value, spec: str) -> str:
    return "n/a" if value is None else format(value, spec)


def _stop_workers(pool: ProcessPoolExecutor, stop, futures: dict, seen: set) -> list:
    """Cancel the queue, SIGTERM the workers' runs, wait for them; (future, metrics) of the
    runs they kept."""
    stop.set()
    for future in futures:
        future.cancel()
    # None once the pool has shut down (a stop as it did): no worker is left
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        with contextlib.suppress(ProcessLookupError):
            os.kill(process.pid, signal.SIGTERM)
    kept = []
    for future in futures:
        if future in seen or future.cancelled():
            continue
        while True:  # wait for it, however many more Ctrl-C come
            try:
                values = future.result(timeout=120)
                break
            except KeyboardInterrupt:
                continue
            except KindFailed as error:  # a user's kind raised in it too: its rows (_one)
                values = getattr(error, "partial", None)
                break
            except BaseException:  # noqa: BLE001 - a broken worker: nothing to keep
                values = None
                break
        if values is not None:
            kept.append((future, values))
    pool.shutdown(wait=True, cancel_futures=True)
    return kept


def claim_sweep_dir(out_dir: Path) -> None:
    """Create ``out_dir``, refusing a file or a folder that holds anything already (an
    earlier sweep's summary and runs are never mixed with, or overwritten by, a new one)."""
    check_sweep_dir(out_dir)
    rundir.prepare_run_dir(out_dir)


def check_sweep_dir(out_dir: Path) -> None:
    """Refuse (UserInputError) an ``--out`` that is a file or a folder holding anything."""
    if out_dir.exists() and not out_dir.is_dir():
        raise UserInputError(f"{out_dir}: --out: expected a folder, found a file")
    if out_dir.is_dir():
        used = sorted(p.name for p in out_dir.iterdir())
        if used:
            shown = ", ".join(used[:5]) + (", ..." if len(used) > 5 else "")
            raise UserInputError(f"{out_dir}: --out: expected a new or empty folder; it holds "
                                 f"{shown} (choose another --out)")


def write_summary(out_dir: Path, results: list[dict], name: str | None = None,
                  grid_keys: list[str] | None = None,
                  not_started: list[str] | None = None) -> None:
    """summary.csv (a row per run, finished or partial: grid values, controller, seed, the
    estimator's kind, every summary metric) and summary.md (mean ± std per grid point and
    controller over the finished runs, with the estimator's kind; the partial ones listed below
    the table, and the folders of ``not_started``, the runs a stop cancelled before they
    started); plots/ (outputs/sweep_plots.py). An
    OSError writing the summary's files propagates; one drawing the plots, once those are
    written, is :class:`PlotsNotWritten`."""
    keys = list(grid_keys or [])

    def point(r: dict) -> tuple:
        return tuple(r.get("grid", {}).get(k, "") for k in keys)

    def order(r: dict) -> tuple:
        return tuple(_value_order(v) for v in point(r))

    results = sorted(results, key=lambda r: (order(r), r["controller"], r["seed"]))
    partial = [r for r in results if not r.get("complete", True)]
    names = summary_metrics(results)
    table = io.StringIO(newline="")
    writer = csv.writer(table)
    writer.writerow((*keys, "controller", "seed", "estimator", *names,
                     *verdicts.TABLE_COLUMNS, "complete"))
    for r in results:
        writer.writerow((*point(r), r["controller"], r["seed"], r.get("estimator", ""),
                         *("" if r.get(k) is None else r.get(k) for k in names),
                         *_check_cells(r), str(r.get("complete", True)).lower()))
    rundir.write_atomic(out_dir / "summary.csv", table.getvalue())  # whole, or not at all
    _write_parquet(out_dir / "summary.parquet", keys, results, point, names)
    results = [r for r in results if r.get("complete", True)]
    head = "".join(f"| {k} " for k in keys)
    lines = [f"{head}| controller | estimator | runs | RMS φ (deg) | φ̂ RMSE (deg) | in view | "
             "data link up | pointing loss (dB) | throughput (Mb/s) | settled runs |",
             "|---" * (len(keys) + 10) + "|"]
    groups = {(point(r), r["controller"]): order(r) for r in results}
    for group in sorted(groups, key=lambda g: (groups[g], g[1])):
        rows = [r for r in results if (point(r), r["controller"]) == group]

        def spread(key: str, rows=rows, scale: float = 1.0) -> str:
            values = np.array([np.nan if r.get(key) is None else r[key] for r in rows],
                              dtype=float) * scale
            values = values[np.isfinite(values)]
            if values.size == 0:
                return "–"
            std = values.std(ddof=1) if values.size > 1 else 0.0
            return f"{values.mean():.2f} ± {std:.2f}"

        settled = sum(r.get("settling_time_s") is not None for r in rows)
        cells = "".join(f"| {v} " for v in group[0])
        estimators = ", ".join(dict.fromkeys(r.get("estimator", "?") for r in rows))
        lines.append(f"{cells}| {group[1]} | {estimators} | {len(rows)} | "
                     f"{spread('rmse_phi_deg')} | "
                     f"{spread('estimation_rmse_phi_deg')} | {spread('in_view_fraction')} | "
                     f"{spread('link_up_fraction')} | {spread('mean_pointing_loss_db')} | "
                     f"{spread('throughput_bps', scale=1e-6)} | {settled}/{len(rows)} |")
    name = name or (results[0]["name"] if results else "(none finished)")
    if not results:
        lines.append("| (none finished) " + "| " * (len(keys) + 9) + "|")
    stopped = [r for r in partial if "failed" not in r]
    if stopped:
        lines += ["", "Partial runs (interrupted or stopped, `\"complete\": false`; not in the "
                  "table): " + ", ".join(f"{r.get('folder', r['controller'])} "
                                         f"({r.get('control_steps', 0)} control steps)"
                                         for r in stopped)]
    if len(stopped) < len(partial):
        lines += ["", "Failed runs (no run folder; `--resume` runs them again): " + ", ".join(
            f"{r.get('folder', r['controller'])} ({r['failed']})" for r in partial
            if "failed" in r)]
    if not_started:
        lines += ["", "Not started (the stop came first; `--resume` runs them): "
                  + ", ".join(not_started)]
    lines += _check_section(results + stopped)
    rundir.write_atomic(out_dir / "summary.md", f"# Sweep of {name}\n\nMean ± std (sample, "
                        "ddof 1) over seeds; the plots (plots/) draw the seeds' range, min to "
                        "max.\n\n" + "\n".join(lines) + "\n")
    if results:
        from uwoc_mj.outputs.sweep_plots import plot_sweep

        try:
            plot_sweep(out_dir)
        except OSError as error:  # summary.csv and summary.md are written by now
            raise PlotsNotWritten(error) from None


def _check_cells(r: dict) -> tuple[str, str, str]:
    """summary.csv's ``check_feasible``, ``check`` (the headline) and ``check_verdicts``
    (every verdict's line, `` | ``-joined on one line) of run ``r``
    (``verdicts.table_cells``)."""
    return verdicts.table_cells([r.get(verdicts.KEY)])


def _check_section(results: list[dict]) -> list[str]:
    """summary.md's verdicts of the link-design check at each run's head: the runs that
    share what it said, named together, with its verdicts; nothing when no run was
    checked."""
    said: dict[tuple, list[str]] = {}
    for r in results:
        rec = r.get(verdicts.KEY)
        if isinstance(rec, dict):
            key = (verdicts.headline(rec), tuple(verdicts.lines(rec)))
            said.setdefault(key, []).append(r.get("folder", r["controller"]))
    if not said:
        return []
    lines = ["", "The link-design check at each run's head (`uwoc-mj check`; metrics.json's "
             "\"check\"):", ""]
    for (headline, text), folders in said.items():
        lines.append(f"- {', '.join(folders)}: {headline}")
        lines += [f"  - {line}" for line in text]
    return lines


class PlotsNotWritten(Exception):
    """The summary's files are written, its plots are not: ``error`` says why."""

    def __init__(self, error: OSError) -> None:
        super().__init__(str(error))
        self.error = error


def summary_metrics(results: list[dict]) -> list[str]:
    """summary.csv's metric columns: :data:`SUMMARY_METRICS`, then every other key that holds a
    number (or null) in any run's metrics.json and nothing else in any, in the order
    metrics.json gives them (the duplex runs' uplink metrics, say): a name that is null in a
    run stopped before its first row and text in the others (``final_lock_state``) is no
    column. The seed and completeness have columns of their own."""
    names = dict.fromkeys(SUMMARY_METRICS)
    text = set()
    for r in results:
        for key, value in r.items():
            if value is None or (isinstance(value, (int, float))
                                 and not isinstance(value, bool)):
                if key not in names and key not in ("seed", "complete"):
                    names[key] = None
            else:
                text.add(key)
    return [name for name in names if name in SUMMARY_METRICS or name not in text]


def _value_order(text: str) -> tuple:
    """Sort key of a grid value as written: numbers (and arrays of them) by value, before
    text, so 4, 8, 12 and 16 come in that order."""
    try:
        return (0, tuple(float(v) for v in text.split(",")))
    except ValueError:
        return (1, text)


def _write_parquet(path: Path, keys: list[str], results: list[dict], point,
                   names: list[str]) -> None:
    """summary.parquet, the same rows as summary.csv with typed columns, if pyarrow is
    installed (it is optional; nothing is written without it)."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return
    columns: dict[str, list] = {k: [point(r)[i] for r in results] for i, k in enumerate(keys)}
    columns["controller"] = [r["controller"] for r in results]
    columns["seed"] = [int(r["seed"]) for r in results]
    columns["estimator"] = [r.get("estimator", "") for r in results]
    for name in names:
        columns[name] = [None if r.get(name) is None else float(r[name]) for r in results]
    cells = [_check_cells(r) for r in results]
    columns["check_feasible"] = [{"true": True, "false": False}.get(cell[0])
                                 for cell in cells]
    columns["check"] = [cell[1] for cell in cells]
    columns["check_verdicts"] = [cell[2] for cell in cells]
    columns["complete"] = [bool(r.get("complete", True)) for r in results]
    partial = path.with_name(path.name + ".partial")
    try:
        pq.write_table(_arrow_table(pa, columns), partial)
        partial.replace(path)
    finally:
        partial.unlink(missing_ok=True)


def _arrow_table(pa, columns: dict[str, list]):
    """``pa.table(columns)``, read by Arrow's CSV reader from the columns written as CSV when
    each holds integers, floats or booleans (with None), text (without None or line breaks) or
    nothing but None:
    the same schema and values as ``pa.table``'s inference gives them, without it asking
    whether each list is a pandas object (which imports pandas when it is installed: 0.45 s
    of CPU, more than a short sweep's summary). Other columns (a grid of arrays) go to
    ``pa.table``."""
    import pyarrow.csv as arrow_csv

    types = {}
    for name, values in columns.items():
        kinds = {type(v) for v in values if v is not None}
        if not kinds:  # no value at all (no run settled, say)
            types[name] = pa.null()
            continue
        if kinds == {bool} or kinds == {int}:
            types[name] = pa.bool_() if kinds == {bool} else pa.int64()
        elif kinds and kinds <= {int, float}:
            types[name] = pa.float64()
        elif kinds == {str} and all(v is not None and "\n" not in v and "\r" not in v
                                    for v in values):
            types[name] = pa.string()
        else:
            return pa.table(columns)
        if None in values and types[name] not in (pa.float64(), pa.bool_()):
            return pa.table(columns)
    text = io.StringIO(newline="")
    writer = csv.writer(text)
    writer.writerow(columns)
    writer.writerows(zip(*columns.values(), strict=True))
    options = arrow_csv.ConvertOptions(column_types=types, null_values=[""],
                                       true_values=["True"], false_values=["False"],
                                       strings_can_be_null=False)
    return arrow_csv.read_csv(io.BytesIO(text.getvalue().encode()), convert_options=options)


def default_jobs() -> int:
    """One process per core."""
    return max(1, os.cpu_count() or 1)


#: Most runs one sweep may plan (grid points times seeds times controllers).
MAX_RUNS = 10_000
MAX_SEED = 2**32 - 1


class ReversedSeedRange(ValueError):
    """A seed range FIRST-LAST with FIRST > LAST; its message says so and how to write it."""


def parse_seeds(text: str) -> list[int]:
    """'0-4' or '0,3,7' (or a mix) as a sorted list of distinct seeds, each 0..2^32-1, at most
    ``MAX_RUNS`` of them (checked before any range is expanded). Raises ValueError, or
    :class:`ReversedSeedRange` for a range whose first seed is above its last."""
    seeds = set()
    for part in text.split(","):
        part = part.strip()
        if "-" in part:
            first, last = (int(v) for v in part.split("-", 1))
            if first > last:
                raise ReversedSeedRange(f"the range {part} is reversed ({first} > {last}): "
                                        f"expected the first seed first, {last}-{first}")
            if not 0 <= first <= last <= MAX_SEED or last - first >= MAX_RUNS:
                raise ValueError(text)
            seeds.update(range(first, last + 1))
        elif part:
            seeds.add(int(part))
        if len(seeds) > MAX_RUNS:
            raise ValueError(text)
    if not seeds or min(seeds) < 0 or max(seeds) > MAX_SEED:
        raise ValueError(text)
    return sorted(seeds)
