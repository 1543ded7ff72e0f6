"""The ``uwoc-mj`` command: ``run``, ``check``, ``render``, ``plot``, ``sweep``, ``envelope``,
``bench``, ``paper``, ``scenarios``, ``schema``, ``export``.

Exit status: 0 done; 2 bad input (a message naming the file, the key and what was expected, no
traceback); 1 anything else (a simulation that became unstable keeps its rows; a file that
cannot be written leaves no metrics.json); 3 a user's kind (a plugin's) raised (named, with the
simulated time and its traceback from its own code on; the rows done kept); 130 interrupted
(Ctrl-C or SIGTERM: the rows done are kept, partial files removed).
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import signal
import sys
import threading
import time
from pathlib import Path

from uwoc_mj.errors import (
    STOPS_PENDING,
    Terminated,
    UserInputError,
    pending_stop,
    raise_pending_stop,
)


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}")
    return value


def _cmd_paper(args: argparse.Namespace) -> int:
    from uwoc_mj.paper.report import reproduce

    started = time.perf_counter()
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise UserInputError(f"{out}: --out: expected a folder, found a file")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise UserInputError(f"{out}: --out: cannot make the folder ({error.strerror})") from None
    result = reproduce(out, seeds=args.seeds, progress=_progress_line)
    t2 = result["table2"]
    rad = result["readings"]["rad"]["table2"]
    print(f"K_LQR = [{result['k_lqr'][0]:.4f}, {result['k_lqr'][1]:.4f}] (paper 0.1287, 0.5764)")
    for name, t in (("degrees", t2), ("radians", rad)):
        print(
            f"Table 2 ({name}, {t['seeds']} seeds): LQR {t['lqr']['x2_rmse']:.4f}/"
            f"{t['lqr']['x3_rmse']:.4f}  P {t['p']['x2_rmse']:.4f}/{t['p']['x3_rmse']:.4f}  "
            f"improvement {t['improvement_pct']['x2']:.2f}%/{t['improvement_pct']['x3']:.2f}%"
            "  (paper 18.09%/8.77%)"
        )
    print(f"wrote {out / 'paper.json'}, {out / 'report.md'}, fig4-9.png "
          f"in {time.perf_counter() - started:.1f} s")
    return 0


def _progress_line(text: str) -> None:
    """A stage's line on stderr (``paper``), after a stop Python swallowed in the stage
    before is acted on (errors.py)."""
    if STOPS_PENDING:
        raise_pending_stop()
    print(text, file=sys.stderr)


def _load_scenario(args: argparse.Namespace):
    from uwoc_mj import scenario as sc
    from uwoc_mj.resources import default_scenario_path, find_scenario

    path = find_scenario(args.scenario) if args.scenario else default_scenario_path()
    table = sc.read_table(path)
    if not {key for key in table if key != "sweep"}:  # empty, comments alone, or [sweep] alone
        print(f"warning: {path} sets nothing: the built-in defaults run", file=sys.stderr)
    if "sweep" in table:  # a study file: its scenario; its [sweep] is sweep's
        from uwoc_mj.sweep import load_study

        loaded = load_study(path)  # the [sweep] table checked too
    else:
        loaded = sc.load(path)
    sc.check_replayable(loaded, str(path))  # before any folder is made
    where = f"{path} (with command-line flags)"
    s = sc.with_overrides(loaded, seed=args.seed, controller=getattr(args, "controller", None),
                          estimator=getattr(args, "estimator", None),
                          duration_s=args.duration_s, where=where)
    return _held_still(s, args, where) if getattr(args, "still", False) else s


def _held_still(s, args: argparse.Namespace, where: str):
    """``run --still``: the gimbals left still (``scenario.STILL_GIMBAL``: no control, the
    still kind: the scan stage at rest, no search)."""
    from uwoc_mj import scenario as sc

    if getattr(args, "controller", None) not in (None, "none"):
        raise UserInputError(f"--still: holds the gimbal still (controller.kind = \"none\"); "
                             f"expected no --controller beside it, got --controller "
                             f"{args.controller}")
    if getattr(args, "estimator", None) is not None:
        raise UserInputError(f"--still: leaves the gimbal still with no tracker (estimator.kind "
                             f"= {sc.STILL_GIMBAL['estimator.kind']!r}: no scan, no search); "
                             f"expected no --estimator beside it, got --estimator "
                             f"{args.estimator}")
    return sc.with_dotted(s, sc.STILL_GIMBAL, where)


def _add_still_arg(parser: argparse.ArgumentParser, suffix: str = "") -> None:
    parser.add_argument("--still", action="store_true",
                        help="leave the gimbals still, the baseline a tracker is judged "
                        "against: controller.kind = none, and a tracker that neither scans "
                        "nor searches (estimator.kind = still, search = false: "
                        "scenario.STILL_GIMBAL)"
                        + suffix)


def _where(args: argparse.Namespace) -> str:
    return f"{args.scenario or 'default scenario'} (with command-line flags)"


def _cmd_run(args: argparse.Namespace) -> int:
    if not args.rerun:
        return _run(args, None)
    # The recording's helper process starts first: it imports Rerun (slow:
    # docs/performance.md) while this one loads the simulator and runs.
    from uwoc_mj.outputs.recording_process import RecordingProcess

    recorder = RecordingProcess()
    try:
        return _run(args, recorder)
    finally:
        recorder.close()


def _run(args: argparse.Namespace, recorder) -> int:
    from uwoc_mj import runner
    from uwoc_mj.outputs import rundir
    from uwoc_mj.scenario import warn_tilt_stop_crossing
    from uwoc_mj.sim.loop import check_memory, control_steps
    from uwoc_mj.sim.world import World

    scenario = _load_scenario(args)
    warn_tilt_stop_crossing(scenario, _where(args), sys.stderr)  # before the check and the run
    sinks = runner.Sinks(rerun=args.rerun, video=_video_options(args), plots=args.plots)
    check_memory(scenario, _where(args), sinks.frame_rate)
    if sinks.plots and control_steps(scenario) < 2:  # refused now, not after the run
        raise UserInputError(
            f"{_where(args)}: --plots: expected a run of at least two control periods to plot "
            f"(duration_s >= {2 * scenario.controller.period_s:g} s at controller.period_s = "
            f"{scenario.controller.period_s:g} s), got duration_s = {scenario.duration_s:g} s "
            f"({control_steps(scenario)} period): lengthen the run, or drop --plots")
    if sinks.video is not None:  # fail before any folder is made, not after the run
        from uwoc_mj.outputs.gl import ensure_gl_backend

        _check_camera(sinks.video.camera)
        ensure_gl_backend()
    existed = bool(args.out) and Path(args.out).exists()
    out = Path(args.out) if args.out else rundir.default_run_dir(scenario)
    with _removed_if_left_empty(out, existed):
        world = World(scenario)  # one compiled world for the check and the run
        verdicts = _print_check_verdicts(scenario, world)
        rundir.prepare_run_dir(out)  # refuse an earlier run's folder before any work
        values, notes = runner.run_scenario(scenario, out, runner.Progress(), sinks, recorder,
                                            world=world, check=verdicts)
    print(runner.summary(values, out))
    for note in notes:
        print("  " + note)
    raise_pending_stop(runner.complete_text(out, sinks, len(notes)))  # one Python swallowed
    return 0


@contextlib.contextmanager
def _removed_if_left_empty(folder: Path, existed: bool):
    """Whatever stops the command inside (an error, Ctrl-C or SIGTERM while the world
    compiles), a run folder it made and left empty is removed."""
    try:
        yield
    except BaseException:
        if not existed:
            with contextlib.suppress(OSError):
                folder.rmdir()  # only if empty
        raise


def _print_check_verdicts(scenario, world) -> dict:
    """The link-design check's verdicts at the head of a run (nothing when it has none), on
    the run's own compiled ``world`` (left at its start state); its record, which the run
    keeps (``outputs/verdicts.py``)."""
    from uwoc_mj.design.check import run_record
    from uwoc_mj.outputs import verdicts

    record = run_record(scenario, world)  # a user's kind, say: skipped, never stops the run
    lines = (verdicts.lines(record) if record["feasible"] is not None
             else [verdicts.headline(record)])
    for line in lines:
        print(f"check: {line}")
    return record


#: ``sweep --no-check`` and ``envelope --no-check``.
_NO_CHECK_HELP = ("skip the link-design check made at each run's head, whose verdicts "
                  "metrics.json and the summary keep (it simulates up to 20 s of motion a "
                  "run, the whole motion where those 20 s refuse it: docs/design.md); the "
                  "runs are the same")


def _cmd_check(args: argparse.Namespace) -> int:
    import json

    from uwoc_mj.design.check import check

    if args.no_motion and args.motion_s is not None:
        raise UserInputError(f"--motion-s: seconds of the motion to simulate, and --no-motion "
                             f"simulates none: expected one of the two, got --no-motion "
                             f"--motion-s {args.motion_s:g}")
    result = check(_load_scenario(args), motion=not args.no_motion, motion_s=args.motion_s)
    if args.json:
        print(json.dumps(result.to_dict(), default=float))
    else:
        print(result.report())
    return 0 if result.feasible else 1


def _size(text: str) -> tuple[int, int]:
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected WIDTHxHEIGHT like 1280x720, got {text!r}") from None
    if not (16 <= width <= 7680 and 16 <= height <= 4320) or width % 2 or height % 2:
        raise argparse.ArgumentTypeError(
            f"expected an even size from 16x16 to 7680x4320 (mp4 needs even sides), got {text}")
    return width, height


_VIDEO_DEFAULTS = {"fps": 30.0, "size": (1280, 720), "camera": "overview", "shadows": False,
                   "crf": 23}


def _crf(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected an integer from 0 to 51, got {text!r}") from None
    if not 0 <= value <= 51:
        raise argparse.ArgumentTypeError(f"expected an integer from 0 to 51, got {text}")
    return value


def _video_options(args: argparse.Namespace, render: bool = False):
    """The video options; without --video (for run) any of them given is an error."""
    from uwoc_mj.runner import VideoOptions

    given = [name for name in _VIDEO_DEFAULTS if getattr(args, name) is not None]
    if not render and not args.video:
        if given:
            flags = ", ".join("--" + name for name in given)
            raise UserInputError(f"{flags}: only used with --video (add --video, or drop them)")
        return None
    value = {name: default if getattr(args, name) is None else getattr(args, name)
             for name, default in _VIDEO_DEFAULTS.items()}
    width, height = value["size"]
    return VideoOptions(fps=value["fps"], width=width, height=height, camera=value["camera"],
                        shadows=value["shadows"], crf=value["crf"])


def _add_video_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--fps", type=_fps, default=None,
                   help="video frames per simulated second (default 30)")
    p.add_argument("--size", type=_size, default=None, help="WxH (default 1280x720)")
    p.add_argument("--camera", default=None,
                   help="overview (default), chase or rx_head_cam")
    p.add_argument("--shadows", action="store_const", const=True, default=None,
                   help="render shadows (about 4x slower)")
    p.add_argument("--crf", type=_crf, default=None,
                   help="H.264 quality: x264's constant rate factor, 0 (lossless) to 51; "
                   "default 23, lower is better and larger")


def _fps(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected frames per second, got {text!r}") from None
    if not (0.1 <= value <= 1000):
        raise argparse.ArgumentTypeError(
            f"expected frames per simulated second from 0.1 to 1000, got {text}")
    return value


def _cmd_render(args: argparse.Namespace) -> int:
    from uwoc_mj import runner
    from uwoc_mj.outputs.gl import ensure_gl_backend
    from uwoc_mj.sim.loop import TRACE_COLUMNS

    run_dir = Path(args.run_dir)
    if not run_dir.is_dir():
        raise UserInputError(f"{run_dir}: expected a run folder written by 'uwoc-mj run'")
    _check_plugins(run_dir / "scenario.toml")  # before any GL or output is set up
    out = Path(args.out) if args.out else run_dir / "video.mp4"
    _check_new_file(out, "--out")  # before the re-run, not after it
    for flag, value in (("--from-s", args.from_s), ("--to-s", args.to_s)):
        if value is not None and not (math.isfinite(value) and value >= 0):
            raise UserInputError(f"{flag}: expected a finite time >= 0 s, got {value}")
    window = (args.from_s, args.to_s if args.to_s is not None else float("inf"))
    if window[1] <= window[0]:
        raise UserInputError(f"--to-s: expected a time after --from-s {args.from_s}")
    options = _video_options(args, render=True)
    _check_camera(options.camera)
    ensure_gl_backend()
    # the replay runs from t = 0 to the window's end: its progress until the frames render
    world, _, trace, frames = runner.rerun_for_frames(run_dir, options.fps, window,
                                                      runner.Progress())
    columns = {name: trace.column(name) for name in TRACE_COLUMNS}
    print(runner.render_frames(world, frames, columns, options, out, window).strip())
    last_s = float(frames.arrays()[0][-1])
    if args.to_s is not None and args.to_s > last_s + 0.5 / options.fps:  # said, not silent
        print(f"note          --to-s {args.to_s:g} is past the run's last frame at "
              f"{last_s:.2f} s: the video ends there")
    return 0


def _check_plugins(path: Path) -> None:
    """A run folder's scenario made with a plugin's kinds needs that plugin installed."""
    from uwoc_mj import scenario as sc

    if path.is_file():
        sc.require_plugins(sc.recorded_plugins(path.read_text(encoding="utf-8",
                                                              errors="replace")), str(path))


def _check_camera(camera: str) -> None:
    """--camera names one of the scene's cameras (they do not depend on the scenario)."""
    from uwoc_mj.outputs.video import camera_id
    from uwoc_mj.scenario import Scenario
    from uwoc_mj.sim.world import build_spec

    try:
        camera_id(build_spec(Scenario()).compile(), camera)
    except UserInputError as error:
        raise UserInputError(f"--camera: {error}") from None


def _check_new_file(out: Path, flag: str) -> None:
    """``out`` can be created: no file there yet, its folder exists and is writable."""
    if out.exists() or out.is_symlink():
        raise UserInputError(f"{out}: {flag}: expected a new file; it exists (choose another)")
    if out.suffix.lower() != ".mp4":
        raise UserInputError(f"{out}: {flag}: expected a file name ending in .mp4")
    folder = out.parent
    if not folder.is_dir():
        raise UserInputError(f"{out}: {flag}: expected an existing folder, {folder} is not one")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise UserInputError(f"{out}: {flag}: expected a folder you can write, {folder} is not")


def _cmd_plot(args: argparse.Namespace) -> int:
    from uwoc_mj.outputs.plots import plot_run

    if (Path(args.run_dir) / "sweep.json").is_file():
        from uwoc_mj.outputs.sweep_plots import plot_sweep

        paths = plot_sweep(Path(args.run_dir))
        if not paths:
            raise UserInputError(f"{args.run_dir}: expected a sweep with finished runs of a "
                                 "grid or of two controllers or more to plot (one "
                                 "controller's mean ± std without a grid is summary.md's "
                                 "line)")
        for path in paths:
            print(path)
        return 0
    for path in plot_run(Path(args.run_dir)):
        print(path)
    return 0


def _seed_list(text: str) -> list[int]:
    from uwoc_mj.sweep import MAX_RUNS, ReversedSeedRange, parse_seeds

    try:
        return parse_seeds(text)
    except ValueError as error:
        reversed_range = f": {error}" if isinstance(error, ReversedSeedRange) else ""
        raise argparse.ArgumentTypeError(
            f"expected seeds like 0-4 or 0,3,7 (integers 0 to 2^32-1, at most "
            f"{MAX_RUNS} of them), got {text!r}{reversed_range}") from None


def _controller_list(text: str) -> list[str]:
    from uwoc_mj.config import _did_you_mean, _other_family, load_plugins
    from uwoc_mj.tracking.control import CONTROLLERS

    try:
        load_plugins()  # a plugin's controllers are choices too
    except UserInputError as error:
        raise argparse.ArgumentTypeError(str(error)) from None
    kinds = list(dict.fromkeys(k.strip() for k in text.split(",") if k.strip()))  # no repeats
    unknown = [k for k in kinds if k not in CONTROLLERS]
    if not kinds or unknown:
        which = "".join(f"; {k!r} is none of them"
                        f"{_did_you_mean(k, CONTROLLERS.names(), quote=True)}"
                        f"{_other_family(CONTROLLERS, k)}" for k in unknown)
        raise argparse.ArgumentTypeError(
            f"expected a comma-separated list of {', '.join(CONTROLLERS.names())}, got "
            f"{text!r}{which}")
    return kinds


def _cmd_sweep(args: argparse.Namespace) -> int:
    import dataclasses

    from uwoc_mj import sweep
    from uwoc_mj.design.check import run_record
    from uwoc_mj.outputs import rundir
    from uwoc_mj.resources import default_scenario_path, find_scenario
    from uwoc_mj.sim.loop import check_memory

    if args.resume and not args.out:
        raise UserInputError("--resume: expected --out naming the sweep folder to resume")
    if args.address is not None and args.engine != "ray":
        raise UserInputError("--address: only used with --engine ray (add --engine ray, or "
                             "drop --address)")
    if args.address is not None and not args.address.strip():
        raise UserInputError("--address: expected HOST:PORT of a running Ray cluster's head "
                             "(or drop --address to start a local Ray), got an empty address")
    flags: dict[str, list] = {}
    for key, values in args.grid or []:
        if key in flags:
            raise UserInputError(f"--grid {key}: given twice; expected each key once, with "
                                 "all its values in one array")
        sweep.check_grid_key(key, f"--grid {key}")
        flags[key] = values
    if args.resume and args.scenario is None:  # the folder's own plan, as it was started
        path = Path(args.out) / "sweep.json"
        scenario, spec = sweep.saved_plan(Path(args.out))
        _check_flags_match_plan(args, flags, scenario, spec, path)
    else:
        path = find_scenario(args.scenario) if args.scenario else default_scenario_path()
        scenario, spec = sweep.load_sweep_file(path, seed=None, duration_s=args.duration_s)
    grid = spec["grid"] | flags
    seeds = args.seeds if args.seeds is not None else spec["seeds"]
    controllers = args.controllers if args.controllers is not None else spec["controllers"]
    check_memory(scenario, _where(args))
    existed = bool(args.out) and Path(args.out).exists()
    out = Path(args.out) if args.out else rundir.default_run_dir(
        dataclasses.replace(scenario, name=f"{scenario.name}-sweep"))
    from_file = set(spec["grid"]) - set(flags)  # the keys the file's [sweep] gave
    label = "--grid" if not from_file else "sweep.grid" if not flags else "--grid or sweep.grid"
    with _removed_if_left_empty(out, existed):
        results = sweep.run_sweep(scenario, out, seeds, controllers,
                                  args.jobs or sweep.default_jobs(), where=f"{path} (sweep)",
                                  grid=grid, resume=args.resume, engine=args.engine,
                                  address=args.address, grid_label=label,
                                  head_check=None if args.no_check else run_record)
    print((out / "summary.md").read_text().strip())
    written = ([] if args.resume else ["sweep.json"]) + ["summary.csv", "summary.md"]
    written += [name for name in ("summary.parquet",) if (out / name).is_file()]
    written += sorted(str(p.relative_to(out)) for p in (out / "plots").glob("*.png"))
    print(f"{len(results)} runs in {out}; wrote {', '.join(written)}")
    raise_pending_stop(f"the sweep in {out} is complete ({len(results)} runs; summary in "
                       f"{out / 'summary.md'})")  # a stop Python swallowed
    return 0


def _cmd_envelope(args: argparse.Namespace) -> int:
    import dataclasses

    from uwoc_mj import sweep
    from uwoc_mj.design.envelope import DEFAULT_POINTS, DEFAULT_REFINE, Axis, find_envelope
    from uwoc_mj.outputs import rundir
    from uwoc_mj.resources import default_scenario_path, find_scenario
    from uwoc_mj.scenario import read_table
    from uwoc_mj.sim.loop import check_memory

    x, y = Axis.parse(args.x, "--x"), Axis.parse(args.y, "--y")
    for axis, flag in ((x, "--x"), (y, "--y")):
        sweep.check_grid_key(axis.key, f"{flag} {axis.key}")
    path = find_scenario(args.scenario) if args.scenario else default_scenario_path()
    scenario, spec = sweep.load_sweep_file(path, seed=None, duration_s=args.duration_s)
    # A study file's [sweep] table gives the seeds and controllers the flags leave unset; its
    # grid is not the envelope's (the axes are --x and --y): say which keys stay at the
    # scenario's value rather than drop them unsaid.
    study = read_table(path).get("sweep", {})
    seeds = args.seeds or (spec["seeds"] if "seeds" in study else [0, 1, 2])
    controllers = args.controllers or (spec["controllers"] if "controllers" in study
                                       else [scenario.controller.kind])
    unused = [key for key in spec["grid"] if key not in (x.key, y.key)]
    if unused:
        print(f"note: {path}: sweep.grid's {', '.join(unused)} not run: the envelope's axes "
              f"are --x {x.label} and --y {y.label}, every other key stays at the scenario's "
              "value (run the grid with uwoc-mj sweep)", file=sys.stderr)
    if args.resume and not args.out:
        raise UserInputError("--resume: expected --out naming the envelope's folder")
    check_memory(scenario, _where(args))
    out = Path(args.out) if args.out else rundir.default_run_dir(
        dataclasses.replace(scenario, name=f"{scenario.name}-envelope"))
    result = find_envelope(
        scenario, out, x, y, target=args.target, seeds=seeds, controllers=controllers,
        jobs=args.jobs or sweep.default_jobs(), where=f"{path} (envelope)",
        points=args.points or DEFAULT_POINTS,
        refine=DEFAULT_REFINE if args.refine is None else args.refine, metric=args.metric,
        resume=args.resume,
        engine=args.engine, address=args.address, check=not args.no_check)
    print(result.summary())
    print(f"wrote {out / 'envelope.csv'}, boundary.csv, envelope.png and the run folders "
          "(level-0, level-1, ...)")
    return 0


def _check_flags_match_plan(args: argparse.Namespace, flags: dict, scenario, spec: dict,
                            path: Path) -> None:
    """With ``--resume`` alone the plan is sweep.json's; a flag that says otherwise is an
    error (a flag that repeats the plan is fine)."""
    import json

    given = [("--seeds", args.seeds, spec["seeds"]),
             ("--controllers", args.controllers, spec["controllers"]),
             ("--duration-s", args.duration_s, scenario.duration_s),
             *((f"--grid {key}", values, spec["grid"].get(key)) for key, values in flags.items())]
    for flag, value, planned in given:
        if value is not None and json.loads(json.dumps(value)) != planned:
            shown = "not in the plan" if planned is None else json.dumps(planned)[:80]
            raise UserInputError(
                f"{path}: --resume: {flag} {json.dumps(value)[:80]} contradicts the sweep's "
                f"plan ({shown}); drop the flag to resume the sweep as it was started, or "
                "start a new sweep in another --out")


def _grid_arg(text: str) -> tuple[str, list]:
    """KEY=<TOML array>, e.g. water.preset=["coastal","clear_ocean"] or duration_s=[10,20]."""
    import tomllib

    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise argparse.ArgumentTypeError(f"expected KEY=[values...], got {text!r}")
    try:
        values = tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        values = None
    if not isinstance(values, list) or not values:
        raise argparse.ArgumentTypeError(
            f"{key.strip()}: expected a non-empty TOML array of values, got {value!r}")
    return key.strip(), values


def _cmd_bench(args: argparse.Namespace) -> int:
    import json

    from uwoc_mj import bench
    from uwoc_mj.sim.loop import check_memory

    if args.all:
        return _bench_all(args)
    scenario = _load_scenario(args)
    check_memory(scenario, _where(args))
    result = bench.run(scenario, repeats=args.repeats)
    if not args.json:
        print(f"scenario {result['scenario']}: {result['steps']} steps of "
              f"{result['timestep_s'] * 1e3:g} ms, control every {result['control_period_s']} s")
        print(f"  bare mj_step       {result['bare_steps_per_s']:12.0f} steps/s "
              f"({result['bare_us_per_step']:.2f} us/step)")
        print(f"  closed loop        {result['closed_loop_steps_per_s']:12.0f} steps/s "
              f"({result['closed_loop_us_per_step']:.2f} us/step)")
        low, high = result["ratio_quartiles"]
        print(f"  ratio to bare      {result['ratio_to_bare_physics']:.3f} (over "
              f"{result['pairs']} paired seconds; their median "
              f"{result['ratio_median_of_pairs']:.3f}, quartiles {low:.3f}-{high:.3f}; the "
              f"fastest runs' "
              f"{result['ratio_of_fastest_runs']:.3f})")
        print(f"  (both with MuJoCo's profiling timer off; plain mj_step with it on "
              f"{result['plain_mj_step_us_per_step']:.2f} us/step, ratio "
              f"{result['ratio_to_plain_mj_step']:.3f}: uwoc_mj/bench.py)")
        if "hydrodynamics_us_per_step" in result:
            print(f"  the vehicle's compiled hydrodynamics "
                  f"{result['hydrodynamics_us_per_step']:.2f} us/step of bare (ratio counting "
                  f"them as overhead: {result['ratio_without_vehicle_forces']:.3f})")
        parts = bench.breakdown(scenario)
        print("  per physics step (us): " + ", ".join(
            f"{name.removesuffix('_us_per_step')} {value:.2f}" for name, value in parts.items()
            if name.endswith("_us_per_step")))
        print(f"  (the breakdown paired over its own {parts['pairs']} seconds with the part "
              f"timer and as many without: bare, split, the tick's parts and the slowdown, "
              f"less the timers, add up to the closed loop; ratio "
              f"{parts['ratio_to_bare_physics']:.3f}, {parts['ratio_of_timed_runs']:.3f} "
              f"timed; split {parts['split_fraction_of_bare']:.3f} of bare)")
    print(json.dumps(result))
    return 0


def _bench_all(args: argparse.Namespace) -> int:
    """Every shipped scenario: ratio to bare physics and realtime factor; the scene's growth."""
    import json

    from uwoc_mj import bench
    from uwoc_mj import scenario as sc
    from uwoc_mj.resources import scenarios_dir, shipped_scenarios

    table = print if not args.json else (lambda *a, **k: None)  # --json: only the JSON line
    table("| scenario | bare (us/step) | closed loop (us/step) | ratio to bare (paired; the "
          "pairs' quartiles) | realtime factor |")
    table("|---|---|---|---|---|")
    scenarios = []
    for name in shipped_scenarios():
        if STOPS_PENDING:  # a stop whose raise Python swallowed (errors.py)
            raise_pending_stop()
        s = sc.with_overrides(sc.load(scenarios_dir() / f"{name}.toml"),
                              duration_s=args.duration_s or 20.0, where=name)
        r = bench.run(s, repeats=args.repeats)
        realtime = s.physics.timestep_s * 1e6 / r["closed_loop_us_per_step"]
        scenarios.append(r | {"name": name, "realtime_factor": realtime})
        low, high = r.get("ratio_quartiles", (math.nan, math.nan))
        table(f"| {name} | {r['bare_us_per_step']:.2f} | {r['closed_loop_us_per_step']:.2f} | "
              f"{r['ratio_to_bare_physics']:.2f} ({low:.2f}-{high:.2f}) | {realtime:.0f} |",
              flush=True)
    table("\n| obstacles | bubbles per s | us per control period | us per step | "
          "ratio to none (median of rounds) |")
    table("|---|---|---|---|---|")
    growth = bench.scene_growth()
    for row in growth:
        table(f"| {row['obstacles']} | {row['bubbles_per_s']} | "
              f"{row['us_per_control_period']:.0f} | {row['us_per_step']:.2f} | "
              f"{row.get('ratio_to_none', math.nan):.3f} |", flush=True)
    if args.json:
        print(json.dumps({"scenarios": scenarios, "scene_growth": growth}))
    return 0


def _add_scenario_args(p: argparse.ArgumentParser, duration_help: str) -> None:
    p.add_argument("scenario", nargs="?", help="scenario .toml (default: the shipped default)")
    p.add_argument("--seed", type=int, help="override the scenario's seed")
    p.add_argument("--duration-s", type=float, help=duration_help)


def _cmd_scenarios(args: argparse.Namespace) -> int:
    import textwrap

    from uwoc_mj.resources import description, find_scenario, shipped_scenarios

    if args.name:  # one scenario: its whole description and where the file is
        path = find_scenario(args.name)
        print(f"{path.stem}\n")
        print(textwrap.fill(description(path) or "(no description)", 92, break_on_hyphens=False))
        print(f"\nfile: {path}\nrun it: uwoc-mj run {args.name}; copy it to edit: "
              f"cp {path} mine.toml")
        return 0
    shipped = shipped_scenarios(long=args.long)
    width = max(len(name) for name in shipped)
    for name, text in shipped.items():
        lines = textwrap.wrap(text, 92 - width - 2, break_on_hyphens=False) if args.long else [text]
        print(f"{name:<{width}}  {lines[0] if lines else ''}")
        for line in lines[1:]:
            print(f"{'':<{width}}  {line}")
    print(f"\nrun one by name from any folder: uwoc-mj run {next(iter(shipped))}")
    if not args.long:
        print("the whole description: uwoc-mj scenarios NAME (or --long for all)")
    return 0


def _cmd_schema(args: argparse.Namespace) -> int:
    import json

    from uwoc_mj.scenario import json_schema

    print(json.dumps(json_schema(sweep=args.sweep), indent=2, ensure_ascii=False))
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    from uwoc_mj import scenario as sc
    from uwoc_mj.resources import find_scenario
    from uwoc_mj.sim.world import World, export_xml

    out = Path(args.out)
    if out.exists():
        raise UserInputError(f"{out}: --out: the file exists; choose another name")
    if not out.parent.is_dir():
        raise UserInputError(f"{out}: --out: the folder {out.parent} does not exist")
    xml = export_xml(World(sc.load(find_scenario(args.scenario))))
    partial = out.with_name(out.name + ".partial")
    partial.write_text(xml)
    os.replace(partial, out)
    print(f"wrote {out}; view it with: python -m mujoco.viewer --mjcf {out} "
          "(keyframe 'scenario' is the start state)")
    return 0


def _controller_kinds() -> tuple[str, ...]:
    from uwoc_mj.tracking.control import CONTROLLERS

    return CONTROLLERS.names()


def _estimator_kinds() -> tuple[str, ...]:
    from uwoc_mj.tracking.trackers import TRACKERS

    return TRACKERS.names()


def _add_estimator_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--estimator", help="override estimator.kind, the tracker (one of: "
                   f"{', '.join(_estimator_kinds())}; docs/trackers.md)")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="uwoc-mj",
        description="Beam alignment between two underwater robots in MuJoCo (EKF + LQR).",
    )
    from uwoc_mj import __version__

    parser.add_argument("--version", action="version", version=f"uwoc-mj {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    scenarios = sub.add_parser("scenarios", help="list the shipped scenarios (run them by name)")
    scenarios.add_argument("name", nargs="?",
                           help="one scenario: its whole description and its file")
    scenarios.add_argument("--long", action="store_true",
                           help="every scenario's whole description")
    scenarios.set_defaults(func=_cmd_scenarios)
    schema = sub.add_parser("schema", help="print the JSON Schema of scenario files (for "
                            "editors and CI: docs/scenarios.md)")
    schema.add_argument("--sweep", action="store_true",
                        help="also allow the [sweep] table that 'uwoc-mj sweep' reads")
    schema.set_defaults(func=_cmd_schema)
    export = sub.add_parser("export", help="a scenario's compiled world as MJCF for the viewer")
    export.add_argument("scenario", help="a shipped scenario's name or a .toml file")
    export.add_argument("--out", required=True, help="the .xml file to write (not overwritten)")
    export.set_defaults(func=_cmd_export)
    paper = sub.add_parser("paper", help="reproduce the paper's Section 4 in its abstract model")
    paper.add_argument("--out", default="paper", help="output folder (default: ./paper)")
    paper.add_argument("--seeds", type=_positive_int, default=20,
                       help="seeds to average Table 2 over (default 20)")
    paper.set_defaults(func=_cmd_paper)

    run = sub.add_parser("run", help="run a scenario headless into a run folder")
    _add_scenario_args(run, "override the scenario's duration_s")
    run.add_argument("--out", help="run folder (default: runs/<name>-<timestamp>)")
    run.add_argument("--controller", help="override controller.kind (one of: "
                     f"{', '.join(_controller_kinds())})")
    _add_estimator_arg(run)
    _add_still_arg(run)
    run.add_argument("--plots", action="store_true", help="also write DIR/plots/*.png")
    run.add_argument("--rerun", action="store_true", help="also write DIR/recording.rrd")
    run.add_argument("--video", action="store_true", help="also write DIR/video.mp4")
    _add_video_args(run)
    run.set_defaults(func=_cmd_run)

    check = sub.add_parser("check", help="the link budget in dB, the pointing budget and "
                           "verdicts: exit 0 feasible, 1 infeasible (docs/design.md)")
    _add_scenario_args(check, "override the scenario's duration_s (the run judged; its whole "
                       "motion is simulated, up to a cap, unless --motion-s says less)")
    _add_estimator_arg(check)
    _add_still_arg(check, " (the check of what run --still runs)")
    check.add_argument("--json", action="store_true", help="print the check as JSON")
    check.add_argument("--no-motion", action="store_true",
                       help="skip the motion-only simulation and its verdicts")
    check.add_argument("--motion-s", type=float, default=None,
                       help="seconds of the motion to simulate (default: the whole run, capped: "
                       "docs/design.md; the check at the head of a run simulates its start)")
    check.set_defaults(func=_cmd_check)

    render = sub.add_parser("render", help="make the video of a finished run, reproducing it")
    render.add_argument("run_dir", help="a run folder written by 'uwoc-mj run'")
    render.add_argument("--out", help="video file (default: DIR/video.mp4; never overwritten)")
    render.add_argument("--from-s", type=float, default=0.0, help="first simulated second shown")
    render.add_argument("--to-s", type=float, help="last simulated second shown")
    _add_video_args(render)
    render.set_defaults(func=_cmd_render)

    plot = sub.add_parser("plot", help="PNG plots of a finished run (DIR/plots/*.png)")
    plot.add_argument("run_dir", help="a run folder written by 'uwoc-mj run'")
    plot.set_defaults(func=_cmd_plot)

    sweep = sub.add_parser("sweep", help="one scenario over seeds and controllers, in parallel")
    sweep.add_argument("scenario", nargs="?", help="scenario .toml (default: the shipped default)")
    sweep.add_argument("--grid", type=_grid_arg, action="append", metavar="KEY=[...]",
                       help="a dotted scenario key and a TOML array of its values, e.g. "
                       "water.preset='[\"coastal\",\"clear_ocean\"]' (repeatable: the cross "
                       "product)")
    sweep.add_argument("--seeds", type=_seed_list, default=None,
                       help="seeds, e.g. 0-9 or 0,3,7 (default: the file's [sweep], or 0-4)")
    sweep.add_argument("--controllers", type=_controller_list, default=None,
                       help="comma-separated controller kinds, of: "
                       f"{', '.join(_controller_kinds())} (default: the file's [sweep], or "
                       "lqr,p: twice the runs of one)")
    sweep.add_argument("--resume", action="store_true",
                       help="run only what is missing or incomplete in --out; without a "
                       "SCENARIO, the plan is the folder's own (sweep.json)")
    sweep.add_argument("--engine", choices=("local", "ray"), default="local",
                       help="local processes (default) or Ray (pip install 'uwoc-mj[ray]')")
    sweep.add_argument("--address", help="with --engine ray: an existing cluster's address "
                       "(default: start a local Ray)")
    sweep.add_argument("--jobs", type=_positive_int, default=None,
                       help="parallel processes (default: one per core)")
    sweep.add_argument("--duration-s", type=float, help="override the scenario's duration_s")
    sweep.add_argument("--no-check", action="store_true",
                       help=_NO_CHECK_HELP)
    sweep.add_argument("--out", help="sweep folder (default: runs/<name>-sweep-<timestamp>)")
    sweep.set_defaults(func=_cmd_sweep, seed=None)

    envelope = sub.add_parser("envelope", help="where the link holds over two keys: a coarse "
                              "grid, then bisection along the boundary (docs/design.md)")
    envelope.add_argument("scenario", nargs="?",
                          help="scenario .toml (default: the shipped default)")
    envelope.add_argument("--x", required=True, metavar="KEY=A:B",
                          help="a numeric key (or a vector's entry, KEY[i]=A:B) and its range")
    envelope.add_argument("--y", required=True, metavar="KEY=C:D", help="the other key")
    envelope.add_argument("--target", type=float, default=0.95,
                          help="the metric's mean over seeds at which the link holds "
                          "(default 0.95)")
    envelope.add_argument("--metric", default="link_up_fraction",
                          choices=("link_up_fraction", "both_up_fraction", "in_view_fraction"),
                          help="what holds means (default: the data link's availability)")
    envelope.add_argument("--points", type=_positive_int, default=None,
                          help="coarse values per key (default: design/envelope.py's "
                          "DEFAULT_POINTS, 5)")
    envelope.add_argument("--refine", type=int, default=None,
                          help="bisections along the boundary (default: DEFAULT_REFINE, 3)")
    envelope.add_argument("--seeds", type=_seed_list, default=None,
                          help="seeds, e.g. 0-2 (default 0-2)")
    envelope.add_argument("--controllers", type=_controller_list, default=None,
                          help="comma-separated controller kinds (default: the scenario's)")
    envelope.add_argument("--resume", action="store_true",
                          help="run only what is missing in --out, the same plan")
    envelope.add_argument("--engine", choices=("local", "ray"), default="local",
                          help="local processes (default) or Ray")
    envelope.add_argument("--address", help="with --engine ray: an existing cluster's address")
    envelope.add_argument("--jobs", type=_positive_int, default=None,
                          help="parallel processes (default: one per core)")
    envelope.add_argument("--duration-s", type=float, help="override the scenario's duration_s")
    envelope.add_argument("--no-check", action="store_true",
                          help=_NO_CHECK_HELP)
    envelope.add_argument("--out", help="envelope folder (default: "
                          "runs/<name>-envelope-<timestamp>)")
    envelope.set_defaults(func=_cmd_envelope, seed=None)

    bench = sub.add_parser("bench", help="closed loop vs bare MuJoCo stepping, steps per second")
    _add_scenario_args(bench, "simulated seconds per repeat (default: the scenario's)")
    bench.add_argument("--repeats", type=_positive_int, default=5)
    bench.add_argument("--json", action="store_true", help="print only the JSON line")
    bench.add_argument("--all", action="store_true",
                       help="every shipped scenario, and the cost as the scene grows")
    bench.set_defaults(func=_cmd_bench)
    return parser


#: The signals whose handler raised while :func:`main` ran, in order: an interrupt raised
#: inside a C extension's initialisation can come out as an ImportError that names it only in
#: words (numpy's, when its C code imports datetime).
_SIGNALLED: list[int] = []


def _raise_terminated(signum, frame) -> None:
    _SIGNALLED.append(signum)
    STOPS_PENDING.append(signum)
    raise Terminated()


def _raise_interrupted(signum, frame) -> None:
    _SIGNALLED.append(signum)
    STOPS_PENDING.append(signum)
    raise KeyboardInterrupt


def _quiet_pending_stop(previous):
    """A ``sys.unraisablehook`` that drops a swallowed Ctrl-C or SIGTERM noted in
    :data:`~uwoc_mj.errors.STOPS_PENDING` (the next poll acts on it and says it in one line)
    and hands anything else to ``previous``."""
    def hook(unraisable) -> None:
        if not (STOPS_PENDING and isinstance(unraisable.exc_value, KeyboardInterrupt)):
            previous(unraisable)
    return hook


@contextlib.contextmanager
def _terminate_like_ctrl_c():
    """While inside, SIGTERM raises :class:`Terminated` (a KeyboardInterrupt) in the main
    thread, so every exit path of Ctrl-C (rows kept, partial files removed) serves it too;
    both are noted in :data:`_SIGNALLED` as they raise (Ctrl-C only where Python's own
    KeyboardInterrupt handles it: a disposition the parent chose stays). Each is also
    noted in :data:`~uwoc_mj.errors.STOPS_PENDING` until the command handles it, so one whose
    raise Python swallowed (in a weakref callback, say) stops the command at the next poll of
    a long loop; Python's "Exception ignored" report of it is not printed."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _SIGNALLED.clear()
    STOPS_PENDING.clear()
    unraisable = sys.unraisablehook
    sys.unraisablehook = _quiet_pending_stop(unraisable)
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    ctrl_c = signal.getsignal(signal.SIGINT)
    if ctrl_c is signal.default_int_handler:
        signal.signal(signal.SIGINT, _raise_interrupted)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
        if ctrl_c is signal.default_int_handler:
            signal.signal(signal.SIGINT, ctrl_c)
        sys.unraisablehook = unraisable
        STOPS_PENDING.clear()  # nothing polls once the command is done


def main(argv: list[str] | None = None) -> int:
    """The command, as a function: its exit status. Ctrl-C and SIGTERM anywhere in it (while
    parsing, importing, working or tearing down, e.g. stopping the recording's helper) give
    130 and a line on stderr, never a traceback."""
    try:
        with _terminate_like_ctrl_c():
            try:
                return _main(argv)
            except Exception:
                stop = pending_stop()  # a stop C code made an error of its own (errors.py)
                if stop is None:
                    raise
                return _interrupted(stop)
    except KeyboardInterrupt as error:  # outside _main's handlers: parsing, teardown
        return _interrupted(error)
    except ImportError as error:  # parsing: the parser's choices import the registries
        interrupt = _interrupt_behind(error)
        if interrupt is None:
            raise
        return _interrupted(interrupt)


def console_main(loading_handler=None) -> None:
    """``uwoc-mj`` and ``python -m uwoc_mj``: exit with :func:`main`'s status. Once it has
    one, Ctrl-C and SIGTERM are ignored while the process exits (the work is done or
    stopped and the status says which; Python restores the default handlers late in its
    teardown, where a signal would kill the process with nothing said).
    ``loading_handler``: the handler ``uwoc_mj/__main__.py`` gave Ctrl-C while this module
    loaded; Python's own (a KeyboardInterrupt, which :func:`main` handles) replaces it here."""
    try:
        if loading_handler is not None and signal.getsignal(signal.SIGINT) is loading_handler:
            signal.signal(signal.SIGINT, signal.default_int_handler)
        status = main()
    except KeyboardInterrupt as error:  # between main's return and here: said in one line
        status = 130
        with contextlib.suppress(KeyboardInterrupt):
            _interrupted(error)
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
    _exit(status)


def _exit(status: int) -> None:
    """End the process with ``status`` once the command is done: what is registered to run at
    exit runs (``atexit``: logging's flush, multiprocessing's and Ray's clean-up), the output
    streams are flushed, and the interpreter's teardown, which frees every module and object
    one by one (0.1 s of CPU with MuJoCo and numpy loaded, a quarter of a short run's), is
    skipped: the command's files are written and closed by then. With another thread still
    running (none of the commands leaves one) the interpreter exits as usual, joining it."""
    import atexit

    run_exit_functions = getattr(atexit, "_run_exitfuncs", None)
    if run_exit_functions is None or threading.active_count() > 1:
        sys.exit(status)
    try:
        run_exit_functions()
        sys.stdout.flush()
        sys.stderr.flush()
    except BaseException:  # a closed pipe, say: the status stands
        pass
    os._exit(status)


#: Longest word of an error message printed whole (a key or value a user pasted by mistake
#: can be any length); longer ones are cut, saying how long they were.
_LONGEST_WORD = 1000


def _clipped(message: str) -> str:
    """``message`` with every word longer than ``_LONGEST_WORD`` characters cut short."""
    words = message.split(" ")
    return " ".join(w if len(w) <= _LONGEST_WORD else f"{w[:200]}... ({len(w)} characters)"
                    for w in words)


def _interrupted(error: BaseException) -> int:
    STOPS_PENDING.clear()  # handled: the command ends here
    detail = str(error) or ("terminated (SIGTERM)" if isinstance(error, Terminated)
                            else "interrupted")
    with contextlib.suppress(Exception, KeyboardInterrupt):
        print(f"uwoc-mj: {detail}", file=sys.stderr)
    return 130


def _interrupt_in(error: BaseException) -> KeyboardInterrupt | None:
    """The Ctrl-C behind ``error``, if it was raised because of one (a KeyboardInterrupt
    inside a C extension's initialisation, e.g. mujoco's, comes out as
    ImportError('initialization failed') caused by it)."""
    seen = set()
    while error is not None and id(error) not in seen:
        if isinstance(error, KeyboardInterrupt):
            return error
        seen.add(id(error))
        error = error.__cause__ or error.__context__
    return None


def _interrupt_behind(error: ImportError) -> KeyboardInterrupt | None:
    """The Ctrl-C or SIGTERM that made an import fail: one in its causes
    (:func:`_interrupt_in`), or, for an ImportError that names it only in words (numpy's C
    initialisation), the last signal that raised while :func:`main` ran; None if neither."""
    interrupt = _interrupt_in(error)
    if interrupt is None and _SIGNALLED:
        interrupt = Terminated() if _SIGNALLED[-1] == signal.SIGTERM else KeyboardInterrupt()
    return interrupt


def _main(argv: list[str] | None) -> int:
    from uwoc_mj.errors import (
        Failed,
        KindFailed,
        PhysicsUnstable,
        is_disk_error,
        why_write_failed,
    )
    from uwoc_mj.outputs.gl import RenderingUnavailable, select_gl_backend_env

    parser = build_parser()
    args = parser.parse_args(argv)
    try:  # headless: before anything imports mujoco; no GL at all for what draws nothing
        select_gl_backend_env(renders=args.func is _cmd_render or bool(getattr(args, "video",
                                                                              False)))
    except UserInputError as error:
        print(f"uwoc-mj: error: {_clipped(str(error))}", file=sys.stderr)
        return 2
    try:
        status = args.func(args)
        # A stop whose raise Python swallowed after the command's last poll (errors.py): the
        # work is done, but the user asked to stop, so the status says interrupted.
        if STOPS_PENDING:
            raise_pending_stop()
        return status
    except UserInputError as error:
        print(f"uwoc-mj: error: {_clipped(str(error))}", file=sys.stderr)
        return 2
    except RenderingUnavailable as error:
        print(f"uwoc-mj: cannot render: {error}", file=sys.stderr)
        return 1
    except KindFailed as error:  # a user's kind raised: its traceback, from its own code
        print(f"uwoc-mj: error: {error}", file=sys.stderr)
        return KindFailed.exit_status
    except (PhysicsUnstable, Failed) as error:
        print(f"uwoc-mj: error: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as error:  # Ctrl-C, or SIGTERM (see _terminate_like_ctrl_c)
        return _interrupted(error)
    except MemoryError:  # more than check_memory foresaw (another process took it, say)
        print("uwoc-mj: error: out of memory (a run folder keeps the rows done, \"complete\": "
              "false); expected a shorter duration_s or a longer controller.period_s, or "
              "more memory free", file=sys.stderr)
        return 1
    except BrokenPipeError:  # e.g. piped into `head`: stop quietly
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - keeps interpreter exit quiet
        return 1
    except OSError as error:
        if not is_disk_error(error):
            raise
        where = f"{error.filename}: " if error.filename else ""  # e.g. `plot`, `render`
        print(f"uwoc-mj: error: cannot write {where}{why_write_failed(error, Path.cwd())}",
              file=sys.stderr)
        return 1
    except ImportError as error:
        interrupt = _interrupt_behind(error)  # Ctrl-C while mujoco (say) was being imported
        if interrupt is None:
            raise
        return _interrupted(interrupt)


if __name__ == "__main__":
    console_main()
