"""The one run pipeline: build the world, run the loop, compute the metrics, write what was asked.

:class:`Run` is a scenario built for running (its world and closed loop); the command line,
``uwoc-mj render``, the library, local and Ray sweeps, ``uwoc-mj bench`` and the Gymnasium
environment all run scenarios through it. :func:`run_scenario` is ``uwoc-mj run``: one
scenario to a run folder (metrics.json, trace.csv, scenario.toml, and the sinks asked for).

The folder is written so that nothing looks complete before it is: scenario.toml first,
trace.csv and metrics.json each written to a temporary name and renamed, metrics.json last.
An interrupted run keeps the rows it had done, with ``"complete": false`` in metrics.json.
Ctrl-C and SIGTERM are held while the rows are written (:class:`SignalsHeld`): one that comes
then acts once the files are in place, so it never costs the rows or leaves a partial file.
"""

from __future__ import annotations

import contextlib
import math
import re
import signal
import sys
import threading
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from uwoc_mj.errors import (
    STOPS_PENDING,
    Failed,
    KindFailed,
    OutputFailed,
    UserInputError,
    pending_stop,
    raise_pending_stop,
    stop_kind,
    why_write_failed,
)
from uwoc_mj.outputs import metrics, verdicts
from uwoc_mj.outputs.rundir import (
    claimed_run_dir,
    prepare_run_dir,
    read_trace_csv,
    write_atomic,
    write_metrics,
    write_trace_csv,
)
from uwoc_mj.scenario import (
    Scenario,
    check_replayable,
    dumps,
    kind_at,
    kind_keys,
    load,
    resolve_topology,
)
from uwoc_mj.sim.loop import (
    ClosedLoop,
    FrameLog,
    PhysicsUnstable,
    check_memory,
    control_steps,
)
from uwoc_mj.sim.streams import Streams
from uwoc_mj.sim.trace import COL, DOWN_METRICS, LINK_STATES, Trace
from uwoc_mj.sim.world import World, steps_per_period
from uwoc_mj.tracking.fading import FADING_MODES, fading_mode
from uwoc_mj.tracking.registry import TRACKERS
from uwoc_mj.tracking.supervisor import HELD, HELD_STILL, LOCK_STATES, TRACK


class Run:
    """One scenario built for running: its :class:`World` (``world``: one already compiled
    for an equal model, reused) and :class:`ClosedLoop` with the generator of ``seed`` (the
    scenario's by default); ``controller`` and ``estimator`` are a user's objects that replace
    the scenario's (tracking/control.py's and tracking/registry.py's interfaces);
    ``trace_ticks`` sizes the trace for a run stopped early (ClosedLoop). The attribute
    ``check``: the link-design check's record made at the run's head
    (``outputs/verdicts.py``), kept in its metrics (None, the default: not checked)."""

    def __init__(self, scenario: Scenario, *, world: World | None = None,
                 seed: int | None = None, controller=None, estimator=None,
                 trace_ticks: int | None = None) -> None:
        check_replayable(scenario, "scenario", controller=controller is not None,
                         estimator=estimator is not None)
        self.scenario = scenario
        self.world = World(scenario) if world is None else world.rebind(scenario)
        self.scenario = self.world.scenario  # placed, with link.length_m (sim/world.py)
        self.seed = scenario.seed if seed is None else int(seed)
        self.loop = ClosedLoop(self.world, Streams(self.seed), trace_ticks)
        if controller is not None:
            self.loop.use_controller(controller)
        if estimator is not None:
            self.loop.use_estimator(estimator)
        self.wall_time_s = 0.0
        self.check: dict | None = None
        #: The user's kind whose code stopped :meth:`simulate`, if one did (kind_failure).
        self.kind_failure: KindFailure | None = None

    @property
    def trace(self) -> Trace:
        return self.loop.trace

    @property
    def sim_time_s(self) -> float:
        return self.loop.sim_time_s

    def simulate(self, progress=None, frames: FrameLog | None = None,
                 max_ticks: int | None = None) -> Trace:
        """Run the loop (see :meth:`ClosedLoop.run`: what it raises, it raises); the trace
        keeps the rows done whatever happens, and ``wall_time_s`` the time taken."""
        started = time.perf_counter()
        try:
            return self.loop.run(progress, frames=frames, max_ticks=max_ticks)
        except Exception as error:  # a user's kind that raised is named (a note, PEP 678)
            self.kind_failure = kind_failure(error, self.scenario)
            if self.kind_failure is not None:
                error.add_note(self.kind_failure.said(
                    f"at t = {self.loop.failed_at_s():.3f} s"))
            raise
        finally:
            self.wall_time_s = time.perf_counter() - started

    def metrics(self, complete: bool = True) -> dict:
        """metrics.json's content for the rows done (with the check's record, if made)."""
        values = metrics.compute(self.loop.trace, self.scenario, self.wall_time_s,
                                 self.loop.sim_time_s, complete)
        if self.check is not None:
            beyond = metrics.motion_beyond_window(self.loop.trace, self.check.get("motion_s"),
                                                  self.scenario.controller.period_s)
            values[verdicts.KEY] = (self.check if beyond is None
                                    else {**self.check, "beyond": beyond})
        return values

    def write(self, out_dir: Path, complete: bool) -> dict:
        """trace.csv and metrics.json (last) of the rows done; the metrics. A file the disk
        refuses is :class:`OutputFailed`, naming it and what the folder keeps."""
        trace = self.loop.trace
        values = self.metrics(complete)
        for name, write in (("trace.csv", lambda path: write_trace_csv(path, trace)),
                            ("metrics.json", lambda path: write_metrics(path, values))):
            try:
                write(out_dir / name)
            except OSError as error:  # the disk full, say: the run cannot be kept
                lost = (f"the run's {trace.rows} control steps are lost" if name == "trace.csv"
                        else "without it the run does not count as finished")
                raise OutputFailed(
                    f"cannot write {out_dir / name}: {why_write_failed(error, out_dir)}. "
                    f"{out_dir} keeps {_holds(out_dir)}, no metrics.json: {lost} (free space "
                    "and run it again)") from None
        return values


class Progress:
    """The run's progress bar on a terminal, with tqdm (nothing when stderr is not one):
    simulated seconds, with the misalignment, V_d, whether the transmitter is in view and the
    data link's state beside it."""

    def __init__(self, stream=None, total_s: float | None = None) -> None:
        self.stream = sys.stderr if stream is None else stream
        self.enabled = self.stream.isatty()
        #: The simulated time the bar fills at (s); the loop's whole run when None.
        self.total_s = total_s
        self._bar = None

    def __call__(self, loop: ClosedLoop) -> None:
        k = loop.trace.rows
        if not self.enabled or k == 0:
            return
        if self._bar is None:
            from tqdm import tqdm

            total_s = loop.n_ticks * loop.period_s if self.total_s is None else self.total_s
            self._bar = tqdm(total=round(total_s, 6), unit="s",
                             desc="[run] simulated", file=self.stream, leave=False,
                             bar_format="{desc} {n:.1f}/{total:.1f} s {bar} {elapsed}{postfix}")
        row = loop.trace.data[k - 1]
        self._bar.n = min(self._bar.total, round(row[COL.t_s] + loop.period_s, 6))
        view = "in view" if row[COL.in_view] else ("BLOCKED" if not row[COL.los]
                                                   else "NO SIGNAL")
        data = LINK_STATES[int(row[COL.link_state])]
        self._bar.set_postfix_str(f"phi {math.degrees(row[COL.phi_rad]):+6.2f} deg, V_d "
                                  f"{row[COL.v_d]:6.3g} V, {view}, data {data}", refresh=False)
        self._bar.refresh()

    def done(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


@dataclass(frozen=True)
class VideoOptions:
    """How ``--video`` and ``uwoc-mj render`` draw: frames per simulated second, size, camera."""

    fps: float = 30.0
    width: int = 1280
    height: int = 720
    camera: str = "overview"
    shadows: bool = False
    crf: int = 23  # H.264 constant rate factor (outputs/video.py)


@dataclass(frozen=True)
class Sinks:
    """Outputs besides metrics and trace; none of them changes the simulated numbers."""

    rerun: bool = False
    video: VideoOptions | None = None
    plots: bool = False

    @property
    def frame_rate(self) -> float | None:
        if self.video is not None:
            return self.video.fps
        return RECORDING_FPS if self.rerun else None


#: Pose rate of recordings made without a video.
RECORDING_FPS = 30.0


def run_scenario(scenario: Scenario, out_dir: Path, progress: Progress | None = None,
                 sinks: Sinks = Sinks(), recorder=None,
                 world: World | None = None, check: dict | None = None
                 ) -> tuple[dict, list[str]]:
    """Run ``scenario`` into ``out_dir`` (already validated); return metrics and sink notes.

    With ``sinks.rerun`` the recording is written by a helper process
    (``outputs/recording_process.py``) that imports Rerun while this one simulates:
    ``recorder`` if the caller started one earlier (the CLI does, before it loads the
    simulator), else one started and stopped here. ``world``: a compiled world to reuse
    (see :class:`Run`). ``check``: the link-design check's record made at the run's head
    (``design/check.py``'s ``run_record``), kept in metrics.json, its summary, states.png and
    the recording (``outputs/verdicts.py``)."""
    check_memory(scenario, "scenario", sinks.frame_rate)  # before anything is allocated
    own = sinks.rerun and recorder is None
    if own:
        from uwoc_mj.outputs.recording_process import RecordingProcess

        recorder = RecordingProcess()
    try:
        return _run(scenario, out_dir, progress, sinks, recorder if sinks.rerun else None,
                    world, check)
    finally:
        if own:
            recorder.close()


class KindFailure(NamedTuple):
    """A user's kind whose code raised (:func:`kind_failure`): its dotted key, its name, the
    plugin that provides it ("distribution version", or None for one registered by hand),
    the method called into its code, and the traceback from that call on."""

    key: str
    kind: str
    plugin: str | None
    method: str
    frames: str

    def said(self, when: str) -> str:
        """One sentence: which kind raised in which method, ``when`` ("at t = 0.500 s")."""
        source = f"plugin {self.plugin}" if self.plugin else "a kind registered outside uwoc-mj"
        return f"{self.key} = {self.kind!r} ({source}) raised in {self.method} {when}"

    @property
    def where(self) -> str:
        """The line of the kind's own code the error came out of ("my_kind.py, line 83"):
        the innermost frame of :attr:`frames` in the file of its first."""
        found = re.findall(r'^  File "([^"]+)", line (\d+)', self.frames, re.MULTILINE)
        if not found:
            return "its own code"
        path = found[0][0]
        line = [n for f, n in found if f == path][-1]
        return f"{path}, line {line}"


def kind_failure(error: BaseException, scenario: Scenario) -> KindFailure | None:
    """The user's kind (a plugin's, or a class registered from outside the package) whose code
    ``error`` was raised in, or None: the scenario's kinds whose class is not uwoc_mj's, found
    in the traceback's frames, outermost first (a frame of the class's own methods, or of a
    function nested in one: a controller's ``command`` lambda; else any frame of its module).
    Bad input, a blow-up and the failures the simulator explains are not a kind's
    (:class:`UserInputError`, :class:`PhysicsUnstable`, :class:`Failed`)."""
    if (isinstance(error, (UserInputError, PhysicsUnstable, Failed, KindFailed))
            or error.__traceback__ is None):
        return None
    users = []
    for key, registry in kind_keys():
        name = type(kind_at(scenario, key)).kind
        cls = registry[name] if name in registry else None
        module = getattr(cls, "__module__", "uwoc_mj")
        if module != "uwoc_mj" and not module.startswith("uwoc_mj."):
            users.append((key, name, registry, cls))
    if not users:
        return None
    frames = list(traceback.walk_tb(error.__traceback__))
    found = None
    for i, (frame, _) in enumerate(frames):
        module, qual = frame.f_globals.get("__name__"), frame.f_code.co_qualname
        for key, name, registry, cls in users:
            prefix = cls.__qualname__ + "."
            if module == cls.__module__ and qual.startswith(prefix):
                found = (i, key, name, registry, qual[len(prefix):].split(".")[0])
                break
        if found is None:
            found = next(((i, key, name, registry, qual) for key, name, registry, cls in users
                          if module == cls.__module__), None)
        if found is not None:
            break
    if found is None:
        return None
    i, key, name, registry, method = found
    plugin = registry.plugin(name)
    shown = traceback.StackSummary.extract((f, n) for f, n in frames[i:])
    text = "".join(shown.format() + traceback.format_exception_only(error)).rstrip("\n")
    return KindFailure(key, name, " ".join(plugin) if plugin else None, f"{method}()",
                       "Traceback (most recent call last):\n" + text)


def _run(scenario: Scenario, out_dir: Path, progress: Progress | None, sinks: Sinks,
         recorder, world: World | None, check: dict | None) -> tuple[dict, list[str]]:
    try:
        run = Run(scenario, world=world)  # compile before anything is written
    except Exception as error:
        failure = kind_failure(error, scenario)
        if failure is None:
            raise
        raise KindFailed(f"{failure.said('while the run was being built')}: "
                         f"{type(error).__name__}: {error}; nothing was written.\n"
                         f"{failure.frames}") from error
    run.check = check
    world, loop = run.world, run.loop
    if recorder is not None:
        recorder.send_model(world.model, scenario)
    if sinks.video is not None:
        from uwoc_mj.outputs.video import camera_id

        camera_id(world.model, sinks.video.camera)  # a bad --camera fails before the run
    frames = FrameLog(sinks.frame_rate) if sinks.frame_rate else None
    prepare_run_dir(out_dir)
    notes: list[str] = []
    with claimed_run_dir(out_dir), SignalsHeld() as held:
        try:
            # inside the try: a signal from the moment scenario.toml exists keeps the rows
            write_atomic(out_dir / "scenario.toml", dumps(scenario))
            run.simulate(progress, frames=frames)
            held.hold()
        except BaseException as error:  # Ctrl-C, SIGTERM (cli.py makes it one), an error
            held.hold()  # a second signal does not stop the rows' write
            _progress_done(progress)
            run.write(out_dir, complete=False)
            stop = _stop_in(error)
            failure = run.kind_failure if stop is None else None
            if failure is not None:
                raise KindFailed(
                    f"{failure.said(f'at t = {loop.failed_at_s():.3f} s')}: "
                    f"{type(error).__name__}: {error}; {out_dir} keeps the {loop.trace.rows} "
                    f"control steps before it (\"complete\": false in metrics.json).\n"
                    f"{failure.frames}") from error
            if stop is None:
                raise
            raise Interrupted(
                f"{stop_kind(stop)} at t = {loop.last_good_time_s():.1f} s: {out_dir} keeps the "
                f"{loop.trace.rows} control steps done (\"complete\": false in metrics.json)"
                f"{_not_made_text(sinks)}") from None
        _progress_done(progress)
        values = run.write(out_dir, complete=True)  # signals held: the rows are kept
        try:
            held.release()  # a signal that came during the write acts now
            write_sinks(out_dir, world, scenario, loop.trace, frames, sinks, notes, recorder,
                        check)
        except BaseException as error:
            stop = _stop_in(error)
            if stop is None and isinstance(error, (OSError, OutputFailed)):  # the disk full
                _output_failed(out_dir, _outputs(sinks)[len(notes)][1], error)
            if stop is None:  # any other failure: nothing claims complete without it either
                (out_dir / "metrics.json").unlink(missing_ok=True)
                raise
            held.hold()
            raise Interrupted(f"{stop_kind(stop)}: {complete_text(out_dir, sinks, len(notes))}"
                              ) from None
    return values, notes


class SignalsHeld:
    """Inside, Ctrl-C and SIGTERM act as their Python handlers say until :meth:`hold`; from
    then on they are held (noted, not acted on) until :meth:`release`, which acts on them in
    the order they came. Leaving the block without a release drops them (the run is being
    stopped already). The first signal that acts holds the rest itself, so a second Ctrl-C
    never stops the write of the rows the first one kept.

    Only signals whose handler is Python code are held (a default or ignored disposition is
    left alone), and only in the main thread, the one where Python runs signal handlers."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self) -> None:
        self.previous: dict = {}
        self.pending: list[int] = []
        self.holding = False

    def __enter__(self) -> SignalsHeld:
        if threading.current_thread() is threading.main_thread():
            for signum in self.SIGNALS:
                handler = signal.getsignal(signum)
                if callable(handler):
                    self.previous[signum] = handler
                    signal.signal(signum, self._arrived)
        return self

    def _arrived(self, signum, frame) -> None:
        if self.holding:
            self.pending.append(signum)
            return
        self.holding = True  # before the handler raises: the rest wait for the write
        self.previous[signum](signum, frame)
        self.holding = False  # it returned: it stops nothing (a sweep worker between runs)

    def hold(self) -> None:
        self.holding = True

    def release(self) -> None:
        """Act on the held signals (their handlers may raise) and stop holding."""
        self.holding = False
        while self.pending:
            signum = self.pending.pop(0)
            self._arrived(signum, None)

    def __exit__(self, *exc) -> None:
        for signum, handler in self.previous.items():
            signal.signal(signum, handler)
        self.previous = {}


def _outputs(sinks: Sinks) -> list[tuple[str, str]]:
    """The outputs asked for, in the order write_sinks writes them: (what, file)."""
    return [(name, file) for name, file, wanted in (
        ("recording", "recording.rrd", sinks.rerun), ("video", "video.mp4", sinks.video),
        ("plots", "plots/", sinks.plots)) if wanted]


def _not_made_text(sinks: Sinks) -> str:
    """What a run stopped before its last row did not make of the outputs asked for (none of
    them: they are drawn from the whole run), and the commands that make them from the rows
    kept ('' when none was asked for). fresh16: a run interrupted with --plots --rerun said
    only what it kept."""
    outputs = _outputs(sinks)
    if not outputs:
        return ""
    names = ", ".join(name for name, _ in outputs)
    how = [how for name, how in (("plots", "`uwoc-mj plot DIR` draws the plots"),
                                 ("video", "`uwoc-mj render DIR` the video"))
           if any(name == asked for asked, _ in outputs)]
    return f"; not made: {names}" + (f" ({', '.join(how)} from the rows kept)" if how else "")


def complete_text(out_dir: Path, sinks: Sinks, written: int) -> str:
    """What a run stopped after its last row keeps: the run complete, the first ``written``
    outputs of :func:`_outputs` written and the rest not finished (none of them left under
    its final name)."""
    outputs = _outputs(sinks)
    finished = "".join(f"; {file} written" for _, file in outputs[:written])
    left = [name for name, _ in outputs[written:]]
    return (f"the run in {out_dir} is complete (metrics.json, trace.csv, scenario.toml)"
            f"{finished}" + (f"; not finished: {', '.join(left)}" if left else ""))


def _output_failed(out_dir: Path, file: str, error: BaseException) -> None:
    """An output asked for could not be written: no metrics.json, which would say the run is
    complete; the run's other files stay (see README's exit status 1)."""
    (out_dir / "metrics.json").unlink(missing_ok=True)
    why = getattr(error, "reason", None) or why_write_failed(error, out_dir)
    raise OutputFailed(
        f"cannot write {out_dir / file}{'/' * file.endswith('/')}: {why}. {out_dir} keeps "
        f"{_holds(out_dir)}; its metrics.json is removed, since not every output asked for "
        "was written (free space and run it again)") from None


def _holds(out_dir: Path) -> str:
    names = sorted(p.name + ("/" if p.is_dir() else "") for p in out_dir.iterdir()
                   if "partial" not in p.name)
    return ", ".join(names) if names else "nothing"


def _progress_done(progress) -> None:
    if progress is not None and hasattr(progress, "done"):
        progress.done()


class Interrupted(KeyboardInterrupt):
    """Ctrl-C or SIGTERM, with what was kept (the CLI prints it; exit status 130)."""


def _stop_in(error: BaseException) -> KeyboardInterrupt | None:
    """The stop that ``error`` is: itself if a KeyboardInterrupt (Ctrl-C, or SIGTERM), the
    stop noted if C code made an error of its own of it (:func:`~uwoc_mj.errors.pending_stop`),
    else None (a blow-up, a failed write, an exit)."""
    if isinstance(error, KeyboardInterrupt):
        return error
    if isinstance(error, Exception) and not isinstance(error, PhysicsUnstable):
        return pending_stop()
    return None


def write_sinks(out_dir: Path, world: World, scenario: Scenario, trace: Trace,
                frames: FrameLog | None, sinks: Sinks,
                notes: list[str] | None = None, recorder=None,
                check: dict | None = None) -> list[str]:
    """Write the asked-for recording, video and plots of a finished run, in that order;
    return notes, one per output written (appended to ``notes`` as each is done).
    ``recorder``: the :class:`~uwoc_mj.outputs.recording_process.RecordingProcess` that
    writes the recording (needed with ``sinks.rerun``; :func:`run_scenario` provides one);
    ``check``: the check's record, logged to the recording (the plots read metrics.json's)."""
    notes = [] if notes is None else notes
    columns = trace.columns()
    # Between outputs, and after the last: a stop whose raise Python swallowed (errors.py)
    # acts there, not after the command has said it is done.
    if STOPS_PENDING:
        raise_pending_stop()
    if sinks.rerun:
        started = time.perf_counter()
        args = (world.model, scenario, *frames.arrays(), columns, frames.mocap_array(),
                frames.spheres, check)
        stats = recorder.write(out_dir / "recording.rrd", *args)
        notes.append(f"recording     {stats['path']} ({stats['bytes'] / 1e6:.2f} MB, "
                     f"{stats['frames']} poses at {frames.fps:g} per simulated second, "
                     f"written in {time.perf_counter() - started:.1f} s); "
                     f"open with: rerun {stats['path']}")
        if STOPS_PENDING:
            raise_pending_stop()
    if sinks.video is not None:
        notes.append(render_frames(world, frames, columns, sinks.video,
                                   out_dir / "video.mp4"))
        if STOPS_PENDING:
            raise_pending_stop()
    if sinks.plots:
        from uwoc_mj.outputs.plots import plot_run

        notes.append("plots         " + ", ".join(str(p) for p in plot_run(out_dir)))
        if STOPS_PENDING:
            raise_pending_stop()
    return notes


def render_frames(world: World, frames: FrameLog, columns: dict, options: VideoOptions,
                  path: Path, window_s: tuple[float, float] | None = None) -> str:
    """Render ``frames`` (optionally only those inside ``window_s``) to ``path``."""
    from uwoc_mj.outputs import video

    times, qpos = frames.arrays()
    mocap = frames.mocap_array()
    spheres = frames.spheres
    if window_s is not None:
        keep = (times >= window_s[0] - 1e-9) & (times <= window_s[1] + 1e-9)
        times, qpos, mocap = times[keep], qpos[keep], mocap[keep]
        spheres = [s for s, k in zip(spheres, keep, strict=True) if k]
    bar = _FrameProgress()
    stats = video.render_video(world.model, times, qpos, columns, path, camera=options.camera,
                               width=options.width, height=options.height, fps=options.fps,
                               shadows=options.shadows, progress=bar, mocap_pos=mocap,
                               crf=options.crf, spheres=spheres,
                               **video.overlay_of(world.scenario))
    bar.done()
    return (f"video         {path} ({stats['frames']} frames, {stats['width']}x"
            f"{stats['height']}, {stats['frames_per_s']:.0f} frames/s rendered)")


class _FrameProgress:
    """The video's progress bar on a terminal (tqdm: frames, time left)."""

    def __init__(self, stream=None) -> None:
        self.stream = sys.stderr if stream is None else stream
        self.enabled = self.stream.isatty()
        self._bar = None

    def __call__(self, i: int, n: int) -> None:
        if not self.enabled:
            return
        if self._bar is None:
            from tqdm import tqdm

            self._bar = tqdm(total=n, unit="frame", desc="[video]", file=self.stream,
                             leave=False)
        self._bar.update(i + 1 - self._bar.n)

    def done(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def rerun_for_frames(run_dir: Path, fps: float,
                     window_s: tuple[float, float] = (0.0, math.inf),
                     progress: Progress | None = None,
                     ) -> tuple[World, Scenario, Trace, FrameLog]:
    """Re-run a run headless from its resolved scenario, sampling frames inside ``window_s``
    (from, to; s, both included).

    The physics reproduces only from t = 0, so the re-run starts there, but it stops at the
    control period that holds the window's last frame, with a trace sized for those periods
    and frames taken inside the window only (the randomness is drawn for the whole run, so
    the rows are the full run's, bit for bit). An interrupted (or blown-up) run is re-run
    at most as far as its trace.csv goes. Raises :class:`UserInputError` if the new trace
    differs from the stored one's same rows (a run folder reproduces, or it was edited, or
    made by another version), or if no frame falls inside the window. ``progress`` (a
    :class:`Progress`) shows the re-run, its total the simulated time it stops at.
    """
    scenario_path, trace_path = run_dir / "scenario.toml", run_dir / "trace.csv"
    for needed in (scenario_path, trace_path):
        if not needed.is_file():
            raise UserInputError(f"{run_dir}: expected a run folder with {needed.name}")
    scenario = load(scenario_path)
    check_replayable(scenario, str(scenario_path))
    check_memory(scenario, str(scenario_path), fps, window_s)
    period_s = scenario.controller.period_s
    n_ticks = control_steps(scenario)
    ticks = _ticks_for_window(scenario, fps, window_s, n_ticks, check=False)
    # one row past the window's periods tells a longer run; a whole run's, an edited one
    stored = read_trace_csv(trace_path, None if ticks >= n_ticks else ticks + 1)
    rows = int(stored["t_s"].size)
    if rows > n_ticks:
        raise UserInputError(f"{trace_path}: expected at most {n_ticks} rows for "
                             f"{scenario_path.name}'s duration_s, found {rows} (edited?)")
    ticks = _ticks_for_window(scenario, fps, window_s, min(rows, ticks))
    run = Run(scenario, trace_ticks=ticks)
    loop = run.loop
    frames = FrameLog(fps, from_s=window_s[0], to_s=window_s[1])
    if progress is not None:
        progress.total_s = ticks * period_s
    try:
        with contextlib.suppress(PhysicsUnstable):  # compared below, like any other run
            run.simulate(progress, frames=frames, max_ticks=ticks)
    finally:
        if progress is not None:
            progress.done()
    same = loop.trace.rows == ticks and all(
        name in stored and np.array_equal(stored[name][:ticks], loop.trace.column(name),
                                          equal_nan=True)
        for name in loop.trace.written_columns())
    if not same:
        raise UserInputError(
            f"{trace_path}: re-running {scenario_path.name} did not reproduce it (was one of "
            "them edited, or the run made by another version of uwoc-mj?)")
    return run.world, scenario, loop.trace, frames


def _ticks_for_window(scenario: Scenario, fps: float, window_s: tuple[float, float],
                      ticks: int, check: bool = True) -> int:
    """The control periods (at most ``ticks``) a replay runs to take the frames inside
    ``window_s``: up to the one holding its last frame, whose row the video's overlay reads.
    If no frame of ``ticks`` periods is inside: :class:`UserInputError` (the CLI's flags),
    or ``ticks`` when not ``check`` (the stored trace's rows say)."""
    timestep_s = scenario.physics.timestep_s
    period = steps_per_period(scenario.controller.period_s, timestep_s)
    inside = FrameLog(fps, from_s=window_s[0], to_s=window_s[1]).frame_steps(
        timestep_s, ticks * period)  # the frames the replay's FrameLog takes
    if inside.size == 0 and not check:
        return ticks
    if inside.size == 0:
        last_s = FrameLog(fps).frame_steps(timestep_s, ticks * period)[-1] * timestep_s
        raise UserInputError(
            f"--from-s/--to-s: expected a window inside the run's 0-{last_s:.2f} s, got "
            f"{window_s[0]:g}-{window_s[1]:g} s")
    return min(ticks, int(inside[-1]) // period + 1)


def _mbps(bps: float) -> str:
    """A bit rate as the summary writes every one: Mb/s, three significant digits."""
    return f"{bps / 1e6:.3g} Mb/s"


def _dbm(value: float | None) -> str:
    return "no power" if value is None else f"{value:.1f} dBm"


def _received_text(values: dict) -> str:
    """The mean received power, on-state and as the OOK average that budgets quote."""
    on, average = values["mean_received_power_dbm"], values.get("mean_received_average_power_dbm")
    if on is None or average is None:
        return _dbm(on)
    return f"{_dbm(on)} on-state ({_dbm(average)} OOK average)"


#: The lock line names the share of the run spent coasting (tracking without signal) from
#: this fraction.
COASTING_SHOWN_FRACTION = 0.1
#: ... and the share held (in lock, the controllers' moves refused) from this one: the belief
#: tracker holds as part of its work (14.5 % of tests/test_fresh_user3.py's long walk), the
#: summary names a hold of most of the run.
HELD_SHOWN_FRACTION = 0.5


def _kinds_text(values: dict) -> str:
    """The summary's first words: the estimator's and the controller's kinds (a metrics.json
    written without ``estimator`` gives the controller alone; ``controller_idle``, a still
    gimbal under a controller that never acts, says so)."""
    estimator = values.get("estimator")
    controller = f"controller {values['controller']}"
    if values.get("controller_idle"):  # the still kind: the controller's command is always 0
        controller += f" idle (the {estimator} estimator holds the gimbal still: no control runs)"
    return controller if estimator is None else f"estimator {estimator}, {controller}"


def _lock_text(values: dict) -> str:
    lock = values.get("time_to_lock_s")
    if lock is None:
        # Never tracking with signal: say where the supervisor spent the run instead (it may
        # coast, tracking without signal, after a fit that found nothing).
        spent = [f"{word} {_percent(values[key])}" for word, key in (
            ("fitting", "fitting_fraction"), ("coasting without signal", "tracking_fraction"),
            ("searching", "searching_fraction")) if values.get(key)]
        return "never locked" + (f" ({', '.join(spent)})" if spent else "")
    losses, diverged = values.get("lock_losses", 0), values.get("divergences", 0)
    lost = f"lost {losses} time{'' if losses == 1 else 's'}"
    text = _lock_start_text(values, lock, lost)
    if diverged:
        text += (f" ({diverged} by the estimate's own divergence, restarted from a "
                 "first-light fit)")
    coasting = values.get("coasting_fraction")
    if coasting and coasting >= COASTING_SHOWN_FRACTION:
        text += f"; coasting without signal {_percent(coasting)} of the run"
    dark = values.get("locked_out_of_view_fraction")
    if dark and dark >= COASTING_SHOWN_FRACTION and values.get("in_view_fraction"):
        text += f"; in lock with the transmitter out of view {_percent(dark)} of the run"
    held = values.get("held_fraction")
    if held and held >= HELD_SHOWN_FRACTION:  # in lock, but the gimbal kept still
        text += f"; held (the controllers' moves refused) {_percent(held)} of the run"
    still = values.get("held_still_fraction")
    if still:  # asked for (estimator.hold_still), and it engaged: always said
        start = values.get("held_still_from_s")
        text += (f"; held as a still gimbal (estimator.hold_still) {_percent(still)} of the "
                 "run" + ("" if start is None else f", first at {start:.1f} s"))
    final = values.get("final_lock_state")
    # Held (the gate's hold, for the still gimbal too) is in lock, as tracking is: no remark.
    in_lock = (None, LOCK_STATES[TRACK], LOCK_STATES[HELD], LOCK_STATES[HELD_STILL])
    return text + (f"; {final} at the end" if final not in in_lock else "")



def _lock_start_text(values: dict, lock: float, lost: str) -> str:
    """'tracking from 1.9 s, lost 0 times' where the first lock (``time_to_lock_s``) had the
    transmitter in view; the tracker's word and the in-view record
    (``time_to_lock_in_view_s``) apart where they disagree: a lock on noise is no tracking of
    the light. A metrics.json written without the key gives the lock time alone."""
    if "time_to_lock_in_view_s" not in values:
        return f"tracking from {lock:.1f} s, {lost}"
    seen = values["time_to_lock_in_view_s"]
    if seen is None:
        return (f"never locked on the light: the tracker reported lock from {lock:.1f} s "
                f"({lost}), the transmitter " + (
                    "never in view" if not values.get("in_view_fraction")
                    else "out of view whenever it was in lock"))
    if seen > lock:
        return (f"tracking from {seen:.1f} s (the tracker reported lock from {lock:.1f} s, "
                f"the transmitter out of view), {lost}")
    return f"tracking from {lock:.1f} s, {lost}"


#: In view less of the run than this while the supervisor tracked, the summary warns that
#: the estimate and the truth disagree (:func:`_diverged_text`).
LOW_IN_VIEW_FRACTION = 0.5


def _diverged_text(values: dict) -> str | None:
    """The warning when the supervisor tracked (``tracking_fraction``, at least half the run)
    while the truth says the transmitter was lost: the RMS misalignment beyond the receiver's
    half field of view, or in view under :data:`LOW_IN_VIEW_FRACTION` of the run. None
    otherwise, and when it never tracked with signal (``time_to_lock_s`` null), or tracked
    with signal under half the run and lost lock (``lock_losses``): it coasted knowing it had
    none, which the lock line says; and for a tracker kind that holds the gimbal still (the
    still kind), whose estimate says "aligned" by construction."""
    tracking, rms = values.get("tracking_fraction"), values["rmse_phi_deg"]
    half_fov, in_view = values.get("receiver_half_fov_deg"), values["in_view_fraction"]
    if not tracking or tracking < 0.5 or half_fov is None:
        return None
    kind = values.get("estimator")
    if kind in TRACKERS and getattr(TRACKERS[kind], "holds_still", False):
        return None  # a still gimbal's "aligned" is its baseline (tracking/still.py), not a belief
    if values.get("time_to_lock_s") is None:  # never tracked with signal: nothing unnoticed
        return None
    # Without signal the supervisor knows it has none: coasting after a loss it noticed
    # (lock_losses) is no divergence unnoticed; tracking with signal for most of the run, or
    # never losing lock, is.
    with_signal = tracking - (values.get("coasting_fraction") or 0.0)
    if with_signal < 0.5 and values.get("lock_losses", 0) > 0:
        return None
    wide, dark = rms > half_fov, in_view < LOW_IN_VIEW_FRACTION
    if not (wide or dark):
        return None
    # A divergence is the estimate and the truth parted while the supervisor said it had the
    # transmitter: an estimate within the settle band (or the field of view, if narrower) of
    # the truth over the periods in lock did not diverge, whatever the light did (a beam never
    # seen on an aligned gimbal: the lock and in-view lines say so), and a search after a loss
    # it noticed is no divergence unnoticed (fresh15's s03: tracked within 0.5 deg for 38 s,
    # a loss noticed, then searching; the whole run's estimate RMS 3.4 deg had said
    # "unnoticed"). A folder from before tracking_estimation_rmse_phi_deg: the whole run's.
    error = values.get("tracking_estimation_rmse_phi_deg",
                       values.get("estimation_rmse_phi_deg"))
    apart = _parted_deg(values)
    if error is None or not error > apart:
        return None
    truth = [f"the true RMS misalignment was {rms:.1f} deg"
             + (f", beyond the {half_fov:.3g} deg half field of view" if wide else "")]
    if dark:
        truth.append(f"the transmitter was in view {_percent(in_view)} of the time")
    return (f"the supervisor reported tracking for {_percent(tracking)} of the run while "
            f"{' and '.join(truth)}, the estimate RMS {error:.1f} deg from the truth while it "
            f"did (beyond {apart:.3g} deg): the estimate diverged unnoticed")


def _parted_deg(values: dict) -> float:
    """How far (RMS) the estimate must be from the truth to have parted from it: the settle
    band, or the receiver's half field of view where that is narrower."""
    return min(values["settle_band_deg"], values["receiver_half_fov_deg"])


def _mean_v_d_text(values: dict) -> str:
    """The pointing chain's mean output: with an amplifier, as its ADC read it (within its
    rails), and beside it the V_d the tracker reads (scaled to the reference gain)."""
    if values.get("mean_adc_v") is None:
        return f"{values['mean_v_d']:.3f} V"
    where = "per quadrant " if values["adc_channels"] == 4 else ""
    return (f"{values['mean_adc_v']:.3f} V {where}at the ADC (rails +-"
            f"{values['adc_full_scale_v']:g} V; {values['mean_v_d']:.4g} V scaled to the "
            f"reference {values['reference_transimpedance_v_a']:g} V/A)")


def _losses_text(values: dict) -> str:
    """'2 losses of view', or 'never in view' for a run that never had the view to lose."""
    if values.get("in_view_fraction") == 0.0:
        return "never in view"
    count = values["view_loss_count"]
    return f"{count} loss{'' if count == 1 else 'es'} of view"


def _percent(value: float | None) -> str:
    return "n/a" if value is None or value != value else f"{100 * value:.1f}%"


def _down_reasons(values: dict) -> str:
    """'blocked 3.0%, out of view 1.2%' for the reasons the data link was down."""
    parts = [f"{LINK_STATES[code]} {_percent(values[key])}" + (
        _unseen_met_text(values) if key == "down_beam_not_seen_fraction" else
        _data_saturated_text(values) if key == "down_saturated_fraction" else "")
        for code, key in DOWN_METRICS.items() if values.get(key)]
    return ", ".join(parts) if parts else "never down"


def _data_saturated_text(values: dict) -> str:
    """Beside "saturated": the share of the run the data receiver's amplifier was at its
    output swing with the pointing sample unclipped (metrics ``data_saturated_fraction``;
    '' when none)."""
    data = values.get("data_saturated_fraction")
    if not data:
        return ""
    return (f" (the data receiver's amplifier at its output swing {_percent(data)} of the run: "
            "its photocurrent times receiver.detector.load_ohm above "
            "receiver.detector.amplifier_swing_v)")


def _unseen_met_text(values: dict) -> str:
    """Beside "beam not seen": the share of the run whose BER met the target while the beam
    was out of the detector's view (metrics ``unseen_ber_met_fraction``), which
    the link budget line's "meets" counts ('' when none)."""
    met = values.get("unseen_ber_met_fraction")
    if not met:
        return ""
    return (f" (out of the detector's view, its sample below the in-view level: the BER met "
            f"the target on {_percent(met)} of the run meanwhile, but the link is up only in "
            "view)")


def _never_met_text(values: dict) -> str:
    """Over the receiver's bandwidth the BER is not met whatever its value (trace
    ``ber_met_fraction`` 0, link_state 5): said beside a BER that would meet it."""
    over = values.get("down_over_bandwidth_fraction")
    return f", never over bandwidth: {_percent(over)} of the run" if over else ""


def _saturated_met_text(values: dict) -> str:
    """Beside the BER's "meets": the share of the run the data receiver's amplifier was at
    its output swing (metrics ``data_saturated_fraction``), where a BER that meets the target
    carries no data ('' when never)."""
    data = values.get("data_saturated_fraction")
    return (f", but the data receiver's amplifier at its output swing {_percent(data)} of the "
            "run, the link down there" if data else "")


def summary(values: dict, out_dir: Path) -> str:
    """The short summary printed at the end of a run, in the vocabulary of metrics.py: in
    view (the pointing signal), data link up (the bit rate at the target BER)."""
    settle, band = values["settling_time_s"], values["settle_band_deg"]
    settle_text = (f"settled (|phi| <= {band} deg) after {settle:.1f} s" if settle is not None
                   else f"never settled (|phi| <= {band} deg)")
    seen = bool(values.get("in_view_fraction"))
    if not seen:  # no signal at all: nothing was aligned
        settle_text = f"never settled (|phi| <= {band} deg): the transmitter was never in view"
    snr_db = values.get("snr_db")
    if snr_db is not None and math.isfinite(snr_db):
        snr_text = f"median SNR {snr_db:.1f} dB"
    elif values.get("los_fraction"):  # the median step received nothing: no number in dB
        snr_text = "median SNR: no signal (nothing received on most steps)"
    else:
        snr_text = "median SNR: no signal (no line of sight)"
    saturated = values.get("saturated_fraction") or 0.0
    light = values.get("pointing_light", "beam")
    return "\n".join([
        f"{values['name']}: {_kinds_text(values)}, seed {values['seed']}, "
        f"{_length_text(values)}{values['sim_time_s']:.1f} s simulated in "
        f"{values['wall_time_s']:.2f} s ({values['realtime_factor']:.0f}x real time)",
        *(["  NO SIGNAL     the transmitter was never in view: nothing below was tracked"]
          if not seen else []),
        f"  misalignment  RMS {values['rmse_phi_deg']:.2f} deg (second half "
        f"{values['rmse_phi_second_half_deg']:.2f}), max {values['max_abs_phi_deg']:.1f} deg, "
        f"{settle_text}",
        *([f"  tilt          RMS {values['rmse_tilt_deg']:.2f} deg, estimation RMSE "
           f"{values['estimation_rmse_tilt_deg']:.2f} deg, total pointing RMS "
           f"{values['rmse_pointing_deg']:.2f} deg"] if "rmse_tilt_deg" in values else []),
        f"  estimation    phi RMSE {values['estimation_rmse_phi_deg']:.2f} deg"
        + (" (ORACLE: the estimator was told the channel's turbulence)"
           if _told_fading(values) else ""),
        f"  lock          {_lock_text(values)}",
        *([f"  WARNING       {diverged}"] if (diverged := _diverged_text(values)) else []),
        f"  in view       the transmitter's {light} {_percent(values['in_view_fraction'])} of "
        f"the time, {_losses_text(values)}, mean V_d "
        f"{_mean_v_d_text(values)}",
        f"  data link     the transmitter's beam up {_percent(values['link_up_fraction'])} at "
        f"{_mbps(values['bit_rate_bps'])} and BER {values['target_ber']:g}; down: "
        f"{_down_reasons(values)}",
        f"  link budget   {snr_text}, mean OOK BER {values['ber']:.2g} (meets "
        f"{values['target_ber']:g} {_percent(values['ber_met_fraction'])} of the time"
        f"{_never_met_text(values)}{_saturated_met_text(values)}), "
        f"received {_received_text(values)}, pointing loss "
        f"{values['mean_pointing_loss_db']:.2f} dB, throughput "
        f"{_mbps(values['throughput_bps'])} over the run (at each step the fastest OOK rate "
        f"meeting the BER, up to {_mbps(values['max_bit_rate_bps'])}"
        + (", twice the receiver's bandwidth)" if values["max_bit_rate_bps"]
           == 2.0 * values["receiver_bandwidth_hz"] else ")"),
        *([f"  WARNING       {fast}"] if (fast := _rate_text(values)) else []),
        *([f"  amplifier     saturated {_percent(saturated)} of the pointing samples"]
          if saturated else []),
        *([f"  WARNING       {spun}"] if (spun := metrics.hull_warning(values)) else []),
        *([f"  WARNING       {stop}"] if (stop := metrics.tilt_stop_warning(values)) else []),
        f"  transmitter   its beam RMS {values['rmse_tx_pointing_deg']:.2f} deg off the "
        "receiver's detector" + (" (its own pointing: steered by its gimbal)"
                                 if _tx_steered(values) else " (fixed to its hull)"),
        *_uplink_lines(values),
        *verdicts.summary_lines(values),
        f"  wrote         {out_dir}/{{metrics.json, trace.csv, scenario.toml}}",
    ])


def _rate_text(values: dict) -> str:
    """Why a bit rate above the receiver's Nyquist rate is never up ('' when it is not)."""
    rate, cap = values["bit_rate_bps"], values["max_bit_rate_bps"]
    if rate <= cap:
        return ""
    return (f"the bit rate {_mbps(rate)} is above the {_mbps(cap)} the receiver carries "
            "(optics/link.py: twice its bandwidth, or channel.max_bit_rate_bps): the data link "
            "is never up; lower channel.bit_rate_bps or give the receiver the bandwidth "
            "(channel.receiver_bandwidth_hz, receiver.detector.load_ohm)")


def _length_text(values: dict) -> str:
    """'link 9.56 m, ' (between the optical sites at the start; the mean if it moved)."""
    start, mean = values.get("start_link_length_m"), values.get("mean_link_length_m")
    if start is None:
        return ""
    moved = mean is not None and abs(mean - start) >= 0.005
    return f"link {start:.2f} m" + (f" (mean {mean:.2f} m)" if moved else "") + ", "


def _tx_steered(values: dict) -> bool:
    """Is the transmitter's beam steered by its gimbal (metrics ``transmitter_steering``;
    a metrics.json without it: it has uplink pointing metrics only when steered or duplex)?"""
    steering = values.get("transmitter_steering")
    return (resolve_topology(steering=steering).tx_steered if steering is not None
            else "uplink_rmse_phi_deg" in values)


def _told_fading(values: dict) -> bool:
    """Was the estimator told the channel's turbulence (metrics ``estimator_fading``; None or
    a name of its own for a tracker without the scenario's fading modes)?"""
    mode = values.get("estimator_fading")
    return mode in FADING_MODES and fading_mode(mode).told


def _uplink_lines(values: dict) -> list[str]:
    """The summary's lines for the other direction (the transmitter's end), if it has one."""
    if "uplink_rmse_phi_deg" not in values:
        return []
    up = {key[len("uplink_"):]: value for key, value in values.items()
          if key.startswith("uplink_")}
    light = {"beacon": "beacon", "beam": "beam"}.get(values.get("pointing_light"), "light")
    lines = []
    if up.get("time_to_lock_s") is not None or up.get("in_view_fraction"):
        aim = (f"the transmitter's gimbal RMS {up['rmse_phi_deg']:.2f} deg (max "
               f"{up['max_abs_phi_deg']:.1f}) off the receiver's {light}; {_lock_text(up)}"
               if _tx_steered(values) else
               f"the transmitter's detector, fixed to its hull, RMS {up['rmse_phi_deg']:.2f} "
               f"deg (max {up['max_abs_phi_deg']:.1f}) off the receiver's {light} (no gimbal "
               "to lock)")
        lines += [
            f"  uplink aim    {aim}",
            f"  uplink view   the receiver's {light} {_percent(up['in_view_fraction'])} of the "
            f"time, {_losses_text(up)}"]
    if "outage_fraction" in up:
        pair = values.get("pair_time_to_acquire_s")
        lines += [
            f"  uplink data   the receiver's beam up {_percent(up['link_up_fraction'])}; down: "
            f"{_down_reasons(up)}; "
            f"received {_received_text(up)}, throughput "
            f"{up['throughput_bps'] / 1e6:.2f} Mb/s",
            f"  both ways     up {_percent(values['both_up_fraction'])} of the time, first "
            + (f"at {pair:.1f} s" if pair is not None else "never")]
    return lines
