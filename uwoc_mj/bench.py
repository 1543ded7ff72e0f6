"""``uwoc-mj bench``: the closed loop against bare MuJoCo stepping of the same model.

Both run in one process on one compiled model: the closed loop (the tick's split step,
channel, EKF, controller, drift, trace) for the scenario's duration, then ``mj_step(m, d,
N)`` for the same number of steps with no tick. The two alternate ``repeats`` times and the
fastest of each counts for the steps a second. Every figure is the thread's CPU time
(``time.thread_time``), not wall time: on a shared machine the other processes' turns on the
core do not count.

What load still does, thread CPU time does not hide: on this project's machine (a KVM guest)
bare ``mj_step`` of one model takes either about 11.5 or about 16-17 µs a step of thread CPU
depending on the moment, for seconds at a time (docs/history/performance.md, "`bench`'s
method"). The fastest closed-loop run and the fastest bare run of a few may then come from different
states, and their ratio moved by up to 0.3 between passes. So the ratio
(``ratio_to_bare_physics``) is paired: inside each closed-loop run, after every second of
simulated time (``PAIR_S``), the same number of bare ``mj_step`` steps of the same model on
a second ``MjData`` (stepped on from the world's start state, with the water as compiled and
MuJoCo's timer off, as ``bare`` steps), timed apart, each pair a few milliseconds apart, in
one state of the machine. The ratio is the pairs' bare time summed over their closed-loop
time summed: both sides meet the same mix of states, and every second of the run weighs
what it costs (the median of the pairs' ratios, ``ratio_median_of_pairs``, with their
quartiles, ``ratio_quartiles``, passes over the rare dear seconds, a first-light fit or a
search, and read kinder). The
closed loop's share keeps everything its run does in that second (its ``begin()`` in the
first), and the refill of its caches after the bare steps. The fastest-runs ratio is kept as
``ratio_of_fastest_runs``. :func:`breakdown` pairs its parts the same way (:class:`Pairs`),
so that they add up to its closed loop and its bare part over the closed loop is its ratio.

The closed loop steps with MuJoCo's profiling timer off (``sim/mujoco_log.py``'s
``untimed``: the mujoco package's clock, read some 38 times a step for ``MjData.timer``, which
nothing in a run reads), and so does the bare stepping it is compared with, so that the ratio
measures the loop's own cost; ``plain_mj_step_us_per_step`` and ``ratio_to_plain_mj_step``
compare it with ``mj_step`` as the mujoco package leaves it, its timer on (what a plain Python
loop of ``mj_step`` costs).

A vehicle's compiled hydrodynamics (motion/native.py) are part of its model's physics: bare
stepping keeps them (without them the BlueROV2 sinks onto the seabed, and the contacts make
that a different, dearer simulation). What they cost is measured apart, with gravity off so
that the hull stays clear of the seabed either way: ``hydrodynamics_us_per_step``, and
``ratio_without_vehicle_forces``, the ratio with that cost counted as overhead instead.
"""

from __future__ import annotations

import statistics
import time
import types
from collections.abc import Callable

import mujoco

from uwoc_mj.motion import native
from uwoc_mj.motion.vehicles import VEHICLES
from uwoc_mj.runner import Run
from uwoc_mj.scenario import Scenario
from uwoc_mj.sim.mujoco_log import untimed
from uwoc_mj.sim.world import vehicle_hulls

#: Simulated seconds of closed loop between the bare and plain steps that pair with them.
PAIR_S = 1.0


def _timed(fn) -> float:
    """The thread's CPU time that ``fn()`` takes (s)."""
    started = time.thread_time()
    fn()
    return time.thread_time() - started


class Pairs:
    """The pairs (module docstring): called as a closed-loop run's ``progress`` after each
    ``PAIR_S`` of it, steps as many bare ``mj_step`` steps on its own ``MjData`` (stepped on
    from the world's start state, with the water as compiled) and times them apart. Each row
    of ``rows``: (steps, the closed loop's seconds since the last pair, the bare steps'
    seconds, and, given a :class:`PartTimer`'s ``totals``, what each part's total grew by in
    those closed-loop seconds). The pair's own bookkeeping and bare steps count in neither
    side. ``clock`` and ``step`` are ``time.thread_time`` and ``mujoco.mj_step`` (a test's
    stand-ins)."""

    def __init__(self, world, totals: dict[str, float] | None = None,
                 clock: Callable[[], float] | None = None, step=None) -> None:
        self.world, self.totals = world, totals
        self.clock = clock if clock is not None else time.thread_time  # bench.time's, now
        self.step = mujoco.mj_step if step is None else step
        self.bare_data = mujoco.MjData(world.model)
        self.rows: list[tuple[int, float, float, dict[str, float]]] = []
        self.closed_s = 0.0  # the closed loop's seconds in the run under way
        self._time = self._cpu = 0.0
        self._seen: dict[str, float] = {}

    def start(self) -> None:
        """Before a closed-loop run: the world and the bare data at the start state."""
        world = self.world
        world.reset()  # the start state, as bare() steps from it (the run resets it again)
        mujoco.mj_copyData(self.bare_data, world.model, world.data)
        self._time = self.closed_s = 0.0
        self._seen = dict(self.totals) if self.totals is not None else {}
        self._cpu = self.clock()

    def __call__(self, _loop) -> None:
        now = self.clock()
        closed_s = now - self._cpu
        self.closed_s += closed_s
        world = self.world
        m, d = world.model, world.data
        n = round((d.time - self._time) / m.opt.timestep)
        # the water as compiled, as bare() steps it (the run's current moves the model's)
        wind, fluid = m.opt.wind.copy(), m.geom_fluid.copy()
        m.opt.wind[:], m.geom_fluid[:] = world.wind, world.geom_fluid
        started = self.clock()
        self.step(m, self.bare_data, n)  # the run's untimed(): MuJoCo's timer off
        ended = self.clock()
        m.opt.wind[:], m.geom_fluid[:] = wind, fluid
        totals, seen = self.totals, self._seen
        if n > 0:
            grown = ({} if totals is None else
                     {name: total - seen.get(name, 0.0) for name, total in totals.items()})
            self.rows.append((n, closed_s, ended - started, grown))
        if totals is not None:
            self._seen = dict(totals)
        self._time = d.time
        self._cpu = self.clock()


def _sums(rows) -> tuple[int, float, float]:
    """:class:`Pairs`' rows summed: steps, closed-loop seconds, bare seconds."""
    return (sum(n for n, _, _, _ in rows), sum(c for _, c, _, _ in rows),
            sum(b for _, _, b, _ in rows))


def paired_parts(rows: list[tuple[int, float, float, dict[str, float]]],
                 split_fraction: float, steps_per_period: int,
                 untimed_rows: list[tuple[int, float, float, dict[str, float]]] | None = None
                 ) -> dict:
    """:func:`breakdown`'s figures from :class:`Pairs`' rows of the runs with the part timer
    (``rows``) and, given, of the runs without it (``untimed_rows``): in µs a physics step
    over the paired seconds, ``bare`` the bare steps beside them, the tick's parts what they
    took in the timed closed-loop seconds, ``split`` the split stepping's cost beyond bare
    (``split_fraction`` of bare, a ratio of adjacent runs), ``timers`` what the part timer's
    own clock reads and hooks add (the timed closed loop less the untimed one at the same
    bare: its ratio, ``ratio_to_bare_physics``, is the untimed runs' pairs', as :func:`run`
    measures it; 0 without ``untimed_rows``), ``physics_slowdown`` the timed closed loop
    less bare, split and tick. So bare, split, the tick's parts (``rest_of_tick`` its
    remainder) and the slowdown, less the timers, add up to ``closed_loop``, the untimed
    closed loop at the timed runs' bare, and bare over it is the ratio."""
    steps, closed, bare = _sums(rows)
    ratio = bare / closed
    if untimed_rows:
        _, untimed_closed, untimed_bare = _sums(untimed_rows)
        ratio = untimed_bare / untimed_closed
    grown: dict[str, float] = {}
    for _, _, _, parts in rows:
        for name, value in parts.items():
            grown[name] = grown.get(name, 0.0) + value
    parts = {name: grown.get(name, 0.0) for name in
             ("channel", "estimator", "controller", "steer", "disturbance")}
    tick = grown.get("tick", 0.0)
    split = split_fraction * bare
    timers = closed - bare / ratio
    us = 1e6 / steps
    out = {"steps_per_period": steps_per_period, "pairs": len(rows), "paired_steps": steps,
           "bare_us_per_step": bare * us, "split_us_per_step": split * us}
    out.update({f"{name}_us_per_step": value * us for name, value in parts.items()})
    out["rest_of_tick_us_per_step"] = (tick - sum(parts.values())) * us
    out["physics_slowdown_us_per_step"] = (closed - bare - split - tick) * us
    out["timers_us_per_step"] = timers * us
    out["closed_loop_us_per_step"] = (closed - timers) * us
    out["timed_closed_loop_us_per_step"] = closed * us
    out["tick_us_per_period"] = tick * 1e6 * steps_per_period / steps
    out["ratio_to_bare_physics"] = ratio
    out["ratio_of_timed_runs"] = bare / closed
    out["split_fraction_of_bare"] = split_fraction
    return out


def run(scenario: Scenario, repeats: int = 3) -> dict:
    """Steps per second of the closed loop and of bare physics, and their ratio."""
    run = Run(scenario)
    world, loop = run.world, run.loop
    m, d = world.model, world.data
    steps = loop.n_ticks * world.steps_per_period

    hydrodynamics = any(VEHICLES.of(config).own_hydrodynamics
                        for config, _ in vehicle_hulls(scenario))

    def plain() -> None:  # mj_step as the mujoco package leaves it: its timer on
        world.reset()
        mujoco.mj_step(m, d, steps)

    def bare() -> None:  # as the loop steps the physics: MuJoCo's timer off
        with untimed():
            plain()

    def weightless(with_forces: bool) -> None:  # the hull stays clear of the seabed either way
        gravity = m.opt.gravity.copy()
        world.reset()
        m.opt.gravity[:] = 0.0
        if not with_forces:
            native.uninstall()
        try:
            with untimed():
                mujoco.mj_step(m, d, steps)
        finally:
            m.opt.gravity[:] = gravity
            native.install()

    pairs = Pairs(world)

    def closed_loop() -> float:
        """One closed-loop run with its pairs; its own thread CPU time (s), the pairs' out."""
        pairs.start()
        loop.run(progress=pairs, chunk_s=PAIR_S)
        return pairs.closed_s

    # Interleaved, so that a burst of load on the machine hits all alike; fastest counts.
    closed, bare_times, plain_times, with_forces, without_forces = [], [], [], [], []
    for _ in range(repeats):
        closed.append(closed_loop())
        bare_times.append(_timed(bare))
        plain_times.append(_timed(plain))
        if hydrodynamics:
            with_forces.append(_timed(lambda: weightless(True)))
            without_forces.append(_timed(lambda: weightless(False)))
    closed_s, bare_s, plain_s = min(closed), min(bare_times), min(plain_times)
    to_bare = [b / c for _, c, b, _ in pairs.rows]
    quartiles = (statistics.quantiles(to_bare, n=4, method="inclusive") if len(to_bare) > 1
                 else [to_bare[0]] * 3)
    extra = {}
    if hydrodynamics:
        cost_s = max(0.0, min(with_forces) - min(without_forces))
        extra["hydrodynamics_us_per_step"] = 1e6 * cost_s / steps
        extra["ratio_without_vehicle_forces"] = (bare_s - cost_s) / closed_s
    return {
        "scenario": scenario.name,
        "steps": steps,
        "timestep_s": m.opt.timestep,
        "control_period_s": scenario.controller.period_s,
        "closed_loop_steps_per_s": steps / closed_s,
        "bare_steps_per_s": steps / bare_s,
        "closed_loop_us_per_step": 1e6 * closed_s / steps,
        "bare_us_per_step": 1e6 * bare_s / steps,
        "repeats": repeats,
        "ratio_to_bare_physics": _sums(pairs.rows)[2] / _sums(pairs.rows)[1],
        "ratio_median_of_pairs": statistics.median(to_bare),
        "ratio_quartiles": [quartiles[0], quartiles[2]],
        "pairs": len(pairs.rows),
        "ratio_of_fastest_runs": bare_s / closed_s,
        "plain_mj_step_us_per_step": 1e6 * plain_s / steps,
        "ratio_to_plain_mj_step": plain_s / closed_s,
        **extra,
    }


def breakdown(scenario: Scenario, repeats: int = 5) -> dict:
    """Where the closed loop's time goes, in microseconds per physics step, measured in place:
    each part of a control period is timed inside a real run (after 49 physics steps the
    caches are cold, and a part costs up to twice what it costs in a tight loop of its own).

    - ``bare``: ``mj_step`` alone (MuJoCo's timer off, as the loop steps); ``split``: the
      periods stepped as the loop steps them (``ClosedLoop.step_period``, compiled where
      built: ``mj_step1``, a no-op in place of the tick, ``mj_step2``, the rest), beyond bare;
    - ``channel``, ``estimator`` (the tracker's step or coast), ``controller``, ``steer``
      (where the end's steering is compiled, ``End._steer`` in one call: the estimator, the
      controller and the command as the run takes them, timed as one part; the other two
      then 0), ``disturbance`` (drift force, current, waves), ``rest_of_tick`` (eq. 6, the scan,
      the trace row and its checks): the tick's parts;
    - ``physics_slowdown``: what the physics steps lose to the tick (its Python evicts
      MuJoCo's caches): the closed loop less bare, split and tick.

    Paired as :func:`run`'s ratio is (the module docstring): each part's time and the closed
    loop's over the seconds of ``repeats`` runs with the part timer, against the bare steps
    timed beside each second (:class:`Pairs`), and as many runs without it, interleaved, for
    what the timer itself costs (``timers``) and the ratio (:func:`paired_parts`): bare,
    split, the tick's parts and the slowdown, less the timers, add up to the closed loop, and
    bare over it is the untimed runs' paired ratio. ``split`` is the median over the repeats
    of the split stepping over the bare run beside it, less one, times the paired bare.
    """
    run = Run(scenario)
    world, loop = run.world, run.loop
    m, d = world.model, world.data
    steps_per_period = world.steps_per_period
    ticks = loop.n_ticks
    steps = ticks * steps_per_period

    def no_op() -> None:
        pass

    def bare() -> None:  # MuJoCo's timer off, as the loop steps (run's docstring)
        world.reset()
        with untimed():
            mujoco.mj_step(m, d, steps)

    # What the compiled period reads of a loop, for one that has written no row: no second
    # Goal Velocities sent (ClosedLoop._send_second), so that the physics stays bare's.
    idle = types.SimpleNamespace(error=None, trace=types.SimpleNamespace(rows=0))

    def split() -> None:  # as ClosedLoop.run steps: a period whole, a no-op for the tick
        world.reset()
        whole = loop._whole  # the compiled period (ClosedLoop.step_period), bound by run()
        with untimed():
            for _ in range(ticks):
                if whole is not None:
                    whole(no_op, idle)
                    continue
                mujoco.mj_step1(m, d)
                no_op()
                mujoco.mj_step2(m, d)
                mujoco.mj_step(m, d, steps_per_period - 1)

    timer = PartTimer()
    hooks = (lambda _loop, _k: timer.start("tick"), lambda _loop, _k: timer.stop("tick"))

    def paired_run(pairs: Pairs, timed: bool) -> None:
        """One closed-loop run paired, with the part timer (the tick's parts, by the loop's
        own hooks) or without it (the loop as :func:`run` times it)."""
        loop.timer = timer if timed else None
        if timed:
            loop.before_tick.append(hooks[0])
            loop.after_tick.append(hooks[1])
        try:
            pairs.start()
            loop.run(progress=pairs, chunk_s=PAIR_S)
        finally:
            loop.timer = None
            if timed:
                loop.before_tick.remove(hooks[0])
                loop.after_tick.remove(hooks[1])

    # Interleaved: a run with the part timer, one without, each paired with the bare steps
    # timed beside it each PAIR_S (Pairs); the split stepping's cost a fraction of the bare
    # run next to it.
    timed, plain = Pairs(world, timer.totals), Pairs(world)
    fractions = []
    for _ in range(repeats):
        paired_run(timed, True)
        paired_run(plain, False)
        bare_s = _timed(bare)
        fractions.append(_timed(split) / bare_s - 1.0)
    return {"scenario": scenario.name,
            **paired_parts(timed.rows, statistics.median(fractions), steps_per_period,
                           plain.rows)}


class PartTimer:
    """The loop's ``timer`` hook: the thread's CPU time per part of the tick, summed over a
    run (s). ``whole``: an end's compiled steering runs under it, timed as the part "steer"
    (sim/loop.py), so that the breakdown times what the untimed run runs."""

    whole = True

    def __init__(self) -> None:
        self.totals: dict[str, float] = {}
        self._started: dict[str, float] = {}

    def start(self, part: str) -> None:
        self._started[part] = time.thread_time()

    def stop(self, part: str) -> None:
        elapsed = time.thread_time() - self._started.pop(part)
        self.totals[part] = self.totals.get(part, 0.0) + elapsed


def rounds(fns: list[Callable[[], object]], repeats: int) -> list[list[float]]:
    """Each of ``fns`` timed once a round (the thread's CPU time, s), ``repeats`` rounds, the
    order turned by one each round so that none always runs first: ``times[i][r]``. Cases
    compared within a round ran a fraction of a second apart, in one state of the machine
    (the module docstring: a state lasts seconds, and one case run after another's repeats
    may meet another)."""
    times: list[list[float]] = [[] for _ in fns]
    for r in range(repeats):
        for i in [(r + j) % len(fns) for j in range(len(fns))]:
            times[i].append(_timed(fns[i]))
    return times


def median_ratios(times: list[list[float]]) -> list[float]:
    """Each case's time over the first case's, within each round (:func:`rounds`), the median
    over the rounds."""
    return [statistics.median(t / base for t, base in zip(case, times[0], strict=True))
            for case in times]


def scene_growth(seconds: float = 20.0, repeats: int = 5) -> list[dict]:
    """Cost of the closed loop as the scene grows: obstacles (boxes off the beam, in the
    MuJoCo model) 0/10/100 and bubble plumes releasing 0/20/200 bubbles a second (outside the
    model, ray-tested analytically). CPU time per control period and per physics step
    (the fastest of ``repeats``), and ``ratio_to_none``: the median over :func:`rounds` of
    each scene's run over the bare scene's run of the same round."""
    from uwoc_mj.scenario import from_dict

    rows, runs = [], []
    for obstacles, rate in ((0, 0), (10, 0), (100, 0), (0, 20), (0, 200)):
        table = {"duration_s": seconds, "water": {"surface_z_m": 4.0},
                 "obstacles": [{"position_m": [2.5, 3.0 + 0.5 * (i % 10), 0.5 + 0.4 * (i // 10)],
                                "half_size_m": [0.1, 0.1, 0.1]} for i in range(obstacles)]}
        if rate:
            table["bubble_plumes"] = [{"position_m": [2.5, 0.0, 0.0], "rate_hz": rate / 2},
                                      {"position_m": [2.0, 0.2, 0.0], "rate_hz": rate / 2}]
        runs.append(Run(from_dict(table, "<bench>")))
        rows.append({"obstacles": obstacles, "bubbles_per_s": rate})
    times = rounds([run.loop.run for run in runs], repeats)
    for row, run, case, ratio in zip(rows, runs, times, median_ratios(times), strict=True):
        ticks, best = run.loop.n_ticks, min(case)
        row.update(us_per_control_period=1e6 * best / ticks,
                   us_per_step=1e6 * best / (ticks * run.world.steps_per_period),
                   ratio_to_none=ratio)
    return rows
