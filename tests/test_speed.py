"""The run path does no avoidable work: what it caches equals what it would recompute, and
what it measures is CPU time. Behaviour only: no timing is asserted."""

import itertools
import types

import numpy as np
import pytest
from helpers import import_root, scenario

from uwoc_mj import bench


def _fake_clock(monkeypatch):
    """bench's clock, replaced: thread_time counts 0, 1, 2, ...; perf_counter must not run."""
    ticks = itertools.count()

    def wall():
        raise AssertionError("wall time read")

    monkeypatch.setattr(bench, "time", types.SimpleNamespace(
        thread_time=lambda: float(next(ticks)), perf_counter=wall))


def test_bench_times_the_threads_cpu_not_the_wall(monkeypatch):
    _fake_clock(monkeypatch)
    result = bench.run(scenario(duration_s=0.2), repeats=1)
    assert result["ratio_to_bare_physics"] == 1.0  # each timed block: one count
    # The pairs: one a simulated second (PAIR_S), the run's 0.2 s in one; the fastest runs'
    # ratio from the closed loop's own time (its pairs' closed shares), not the pairs'.
    assert result["pairs"] == 1 and result["ratio_of_fastest_runs"] == 1.0
    assert result["ratio_to_plain_mj_step"] == 1.0
    timer = bench.PartTimer()
    timer.start("channel")
    timer.stop("channel")
    assert timer.totals == {"channel": 1.0}


def test_bench_pairs_step_bare_physics_from_the_worlds_start(monkeypatch):
    # The paired bare steps are bare()'s physics: from the world's start state in every
    # repeat (its poses, not the model's qpos0, nor where the last run ended), as many steps
    # as the closed loop's second, stepped on from one second to the next.
    import mujoco

    calls = []
    real_step = mujoco.mj_step

    def recording_step(m, d, n=1):
        calls.append((d.qpos.copy(), d.time, n))
        real_step(m, d, n)

    monkeypatch.setattr(bench, "mujoco", types.SimpleNamespace(
        MjData=mujoco.MjData, mj_copyData=mujoco.mj_copyData, mj_step=recording_step))
    swaying = scenario(duration_s=2.5)
    result = bench.run(swaying, repeats=2)
    assert result["pairs"] == 6
    # each repeat: its closed loop's three pairs, then bare() and plain() (one call each)
    pairs = calls[0:3] + calls[5:8]
    assert [n for *_, n in pairs] == [500, 500, 250] * 2
    assert [t for _, t, _ in pairs] == pytest.approx([0.0, 1.0, 2.0] * 2)
    from uwoc_mj.runner import Run

    world = Run(swaying).world
    world.reset()
    start_qpos = world.data.qpos.copy()
    assert not np.array_equal(start_qpos, world.model.qpos0)  # the test can tell them apart
    assert np.array_equal(pairs[0][0], start_qpos) and np.array_equal(pairs[3][0], start_qpos)


def test_bench_pairs_keep_each_sides_seconds_and_each_parts_growth_apart():
    # Pairs' bookkeeping on a scripted clock: the closed loop's seconds since the last pair
    # (not the bare steps', not the pair's own), the bare steps' seconds (2 a step here),
    # as many steps as the simulated time moved, and what each part's total grew by.
    from uwoc_mj.runner import Run

    world = Run(scenario(duration_s=3.0)).world
    clock = {"now": 100.0}
    stepped = []

    def step(m, d, n):
        stepped.append(n)
        clock["now"] += 2.0 * n

    totals = {"tick": 0.0}
    pairs = bench.Pairs(world, totals, clock=lambda: clock["now"], step=step)
    pairs.start()
    dt = world.model.opt.timestep
    for closed_s, tick_s, channel_s, simulated_s in ((5.0, 3.0, 1.0, 1.0), (7.0, 4.0, 0.5, 1.0),
                                                   (1.0, 0.0, 0.0, 0.0)):
        clock["now"] += closed_s
        totals["tick"] += tick_s
        totals["channel"] = totals.get("channel", 0.0) + channel_s
        world.data.time += simulated_s
        pairs(None)
    n = round(1.0 / dt)
    assert stepped == [n, n, 0]
    # the third call: no simulated time, no row (its closed second still counts in the run's)
    assert pairs.rows == [(n, 5.0, 2.0 * n, {"tick": 3.0, "channel": 1.0}),
                          (n, 7.0, 2.0 * n, {"tick": 4.0, "channel": 0.5})]
    assert pairs.closed_s == 13.0
    got = bench.paired_parts(pairs.rows, 0.25, 50)
    us = 1e6 / (2 * n)
    assert got["bare_us_per_step"] == pytest.approx(4.0 * n * us, rel=1e-12)
    assert got["split_us_per_step"] == pytest.approx(0.25 * 4.0 * n * us, rel=1e-12)
    assert got["channel_us_per_step"] == pytest.approx(1.5 * us, rel=1e-12)
    assert got["rest_of_tick_us_per_step"] == pytest.approx(5.5 * us, rel=1e-12)
    assert got["tick_us_per_period"] == pytest.approx(7.0 * 1e6 * 50 / (2 * n), rel=1e-12)
    assert got["ratio_to_bare_physics"] == pytest.approx(4.0 * n / 12.0, rel=1e-12)
    assert got["pairs"] == 2 and got["paired_steps"] == 2 * n
    assert got["timers_us_per_step"] == 0.0  # no untimed runs: nothing to tell them by
    # untimed runs whose closed loop is 10 s where bare took 4n: the timed runs' 12 s at the
    # same bare less 10 s are the timers', and the ratio is the untimed runs'
    untimed = [(n, 4.0, 1.0 * n, {}), (n, 6.0, 3.0 * n, {})]
    got = bench.paired_parts(pairs.rows, 0.25, 50, untimed)
    assert got["ratio_to_bare_physics"] == pytest.approx(4.0 * n / 10.0, rel=1e-12)
    assert got["ratio_of_timed_runs"] == pytest.approx(4.0 * n / 12.0, rel=1e-12)
    assert got["timers_us_per_step"] == pytest.approx(2.0 * us, rel=1e-12)
    assert got["closed_loop_us_per_step"] == pytest.approx(10.0 * us, rel=1e-12)


def test_bench_breakdown_parts_add_up_to_its_closed_loop_and_its_ratio(monkeypatch):
    # On the counting clock: the breakdown's bare, split, tick parts and slowdown, less the
    # timers, sum to its closed loop over the pairs of every repeat, and bare over the closed
    # loop is its ratio (the untimed runs' pairs', not the fastest runs').
    _fake_clock(monkeypatch)
    swaying = scenario(duration_s=2.5)
    got = bench.breakdown(swaying, repeats=2)
    assert got["pairs"] == 6 and got["paired_steps"] == 2 * 1250
    names = ("bare", "split", "channel", "estimator", "controller", "steer", "disturbance",
             "rest_of_tick", "physics_slowdown")
    total = sum(got[f"{name}_us_per_step"] for name in names) - got["timers_us_per_step"]
    assert total == pytest.approx(got["closed_loop_us_per_step"], rel=1e-12)
    # the counting clock reads more often with the part timer: its runs count more
    assert got["timers_us_per_step"] > 0
    assert got["ratio_of_timed_runs"] < got["ratio_to_bare_physics"]
    assert got["ratio_to_bare_physics"] == pytest.approx(
        got["bare_us_per_step"] / got["closed_loop_us_per_step"], rel=1e-12)
    # each pair's bare steps: one count; bare() and split(): one count each (fraction 0)
    assert got["bare_us_per_step"] == pytest.approx(6 * 1e6 / 2500, rel=1e-12)
    assert got["split_fraction_of_bare"] == 0.0
    assert got["tick_us_per_period"] > 0 and got["channel_us_per_step"] > 0


def test_bench_rounds_compare_cases_within_a_round_in_turned_order(monkeypatch):
    # A machine whose speed moves between rounds (here 1x, 1.6x, 1x, 1.3x): each case's cost
    # over the first's, within a round, is the cases' own ratio whatever the state, where
    # the fastest of each case would pair states that differ.
    clock = {"now": 0.0}
    monkeypatch.setattr(bench, "time", types.SimpleNamespace(thread_time=lambda: clock["now"]))
    states, calls = iter([1.0] * 3 + [1.6] * 3 + [1.0] * 3 + [1.3] * 3), []

    def case(cost: float, name: str):
        def fn() -> None:
            calls.append(name)
            clock["now"] += cost * next(states)
        return fn

    times = bench.rounds([case(1.0, "a"), case(1.25, "b"), case(2.0, "c")], repeats=4)
    assert calls == list("abcbcacababc")  # each round starts one case later
    assert bench.median_ratios(times) == pytest.approx([1.0, 1.25, 2.0], rel=1e-12)
    assert [len(t) for t in times] == [4, 4, 4]


def _modules_after_a_run(tmp_path, scenario_name: str, *flags: str,
                         duration_s: float = 0.2) -> set[str]:
    import subprocess
    import sys

    code = ("import sys\nfrom uwoc_mj.cli import main\n"
            f"assert main(['run', '{scenario_name}', '--duration-s', '{duration_s}', "
            f"*{list(flags)!r}, '--out', r'{tmp_path / 'run'}']) == 0\n"
            "print('scipy:', *sorted(m for m in sys.modules if m.startswith('scipy')))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=tmp_path, check=True,
                          env={"PYTHONPATH": import_root(), "PATH": "/usr/bin:/bin"})
    return set(done.stdout.strip().splitlines()[-1].split()[1:])


def test_a_run_imports_no_scipy_unless_its_filter_needs_it(tmp_path):
    # tracking_sway: an LQR designed (the Riccati equation solved) and the bearing filter.
    assert _modules_after_a_run(tmp_path, "tracking_sway") == set()
    # The paper's filter inverts S with scipy.linalg (as filterpy does, bit for bit); still
    # no scipy.optimize or scipy.special.
    (tmp_path / "p").mkdir()
    plain = _modules_after_a_run(tmp_path / "p", "default")
    assert not any(m.startswith(("scipy.optimize", "scipy.special")) for m in plain)
    # The belief's normal CDF and its inverse are belief.c's (scipy's bits), through its
    # first dark samples on `turbulence` (10.5 s on).
    (tmp_path / "b").mkdir()
    belief = _modules_after_a_run(tmp_path / "b", "turbulence", "--estimator", "belief",
                                  duration_s=12.0)
    assert not any(m.startswith("scipy.special") for m in belief), belief


def test_no_tracker_imports_a_module_inside_its_control_periods(tmp_path):
    """Each tracker kind on its scenario, from its first period through the first-light fit
    and the first tracking periods: the loop's "estimator" and "controller" parts import
    nothing (a first import, numpy.ma's for np.median, scipy.special's or a compiled
    module's, costs milliseconds of that one period)."""
    import subprocess
    import sys

    code = (
        "import sys, tomllib\n"
        "from uwoc_mj.resources import find_scenario\n"
        "from uwoc_mj.runner import Run\n"
        "from uwoc_mj.scenario import from_dict\n"
        "kind, name, seconds = sys.argv[1], sys.argv[2], float(sys.argv[3])\n"
        "path = find_scenario(name)\n"
        "table = tomllib.loads(path.read_text())\n"
        "table['duration_s'] = seconds\n"
        "table['estimator'] = {'kind': kind}\n"
        "run = Run(from_dict(table, str(path)))\n"
        "new = set()\n"
        "class Timer:\n"
        "    def start(self, part):\n"
        "        self.before = set(sys.modules)\n"
        "    def stop(self, part):\n"
        "        if part in ('estimator', 'controller'):\n"
        "            new.update(set(sys.modules) - self.before)\n"
        "run.loop.timer = Timer()\n"
        "run.simulate()\n"
        "print(sorted(new))\n")
    # The belief on `turbulence` meets its first dark sample with the gain known at 10.5 s:
    # scipy.special's import (ndtr, ndtri) was there.
    for kind, name, seconds in (("belief", "two_axis", 1.2), ("circular_scan", "two_axis", 1.2),
                                ("quadrant", "quadrant", 1.2), ("target_motion", "default", 1.2),
                                ("paper", "default", 1.2), ("belief", "turbulence", 12.0)):
        out = subprocess.run([sys.executable, "-c", code, kind, name, str(seconds)],
                             capture_output=True,
                             text=True, cwd=tmp_path, check=True,
                             env={"PYTHONPATH": import_root(), "PATH": "/usr/bin:/bin",
                                  "MUJOCO_GL": "egl"})
        assert out.stdout.strip().splitlines()[-1] == "[]", (kind, name, out.stdout)


def test_the_riccati_doubling_agrees_with_scipy_on_the_trackers_models():
    import numpy as np
    import scipy.linalg

    from uwoc_mj.tracking.bearing_ekf import axis_model
    from uwoc_mj.tracking.control import solve_dare

    for order, decay in ((1, 1.0), (2, 0.9), (2, 0.5)):
        A, B = axis_model(order, decay)  # noqa: N806
        for q, r in (((30.0, 1.0), 1000.0), ((1.0, 1.0), 1.0), ((1e3, 10.0), 1e5)):
            Q = np.diag(list(q) + [0.0] * (A.shape[0] - 2))  # noqa: N806
            R = np.array([[r]])  # noqa: N806
            expected = scipy.linalg.solve_discrete_are(A, B, Q, R)
            np.testing.assert_allclose(solve_dare(A, B, Q, R), expected, rtol=1e-9,
                                       atol=1e-12 * np.abs(expected).max())
    # alpha undamped and out of the input's reach: no stabilising solution, as scipy finds.
    A, B = axis_model(2, 1.0)  # noqa: N806
    with pytest.raises(ArithmeticError):
        solve_dare(A, B, np.diag([30.0, 1.0, 0.0]), np.array([[1000.0]]))


def test_the_remembered_responses_equal_the_recomputed_ones():
    import math

    from uwoc_mj.runner import Run

    loop = Run(scenario(duration_s=0.2, receiver={"optics": "quadrant", "axes": ["pan", "tilt"]},
                        channel={"model": "physical"}, estimator={"kind": "quadrant"})).loop
    context = loop.receiver.pointing.context
    for f in (context.response, context.response_slope, context.qpd_response,
              context.qpd_response_slope):
        raw = f.__wrapped__
        for x in (0.3, -0.3, 1e-3, 2.5, 0.3, math.nan):  # 0.3 again: remembered
            assert f(x) == raw(x) or (math.isnan(f(x)) and math.isnan(raw(x)))
        assert math.copysign(1.0, f(-0.0)) == math.copysign(1.0, raw(-0.0))
        assert math.copysign(1.0, f(0.0)) == math.copysign(1.0, raw(0.0))
    calls = []

    from uwoc_mj.sim.pointing import remembered

    square = remembered(lambda x: calls.append(x) or x * x)
    assert [square(v) for v in (2.0, 2.0, 3.0, 2.0)] == [4.0, 4.0, 9.0, 4.0]
    assert calls == [2.0, 3.0]  # each argument evaluated once


def test_the_rays_tested_together_are_each_rays_own_test():
    import numpy as np

    from uwoc_mj.optics.bubbles import segment_hits_spheres, segments_hit_spheres

    rng = np.random.default_rng(3)
    for _ in range(200):
        origins = rng.uniform(-1, 1, (7, 3))
        directions = rng.normal(size=(7, 3))
        directions /= np.linalg.norm(directions, axis=1)[:, None]
        lengths = rng.uniform(0.1, 3.0, 7)
        n = int(rng.integers(0, 40))
        centres, radii = rng.uniform(-2, 2, (n, 3)), rng.uniform(0.01, 0.5, n)
        together = segments_hit_spheres(origins, directions, lengths, centres, radii)
        alone = [segment_hits_spheres(o, d, length, centres, radii)
                 for o, d, length in zip(origins, directions, lengths, strict=True)]
        np.testing.assert_array_equal(together, alone)


def test_the_aperture_fraction_counts_each_ray_against_geoms_and_every_bubble():
    """The channel's seven rays, with bubbles beside and on the beam, against each ray cast
    alone: mj_ray for the geoms and the one-ray sphere test over every bubble."""
    import numpy as np

    from uwoc_mj.optics.bubbles import segment_hits_spheres
    from uwoc_mj.runner import Run

    loop = Run(scenario(duration_s=0.2, channel={"aperture_radius_m": 0.02})).loop
    loop.begin()
    channel = loop.receiver.channel
    rng = np.random.default_rng(5)
    pd, led = channel._pd_pos.copy(), channel._led_pos.copy()
    fractions = set()
    for _ in range(60):
        s = rng.uniform(0.1, 0.9, 12)[:, None]
        centres = pd + s * (led - pd) + rng.normal(0.0, 0.02, (12, 3))
        channel.spheres = (centres, rng.uniform(0.002, 0.01, 12))
        measured = channel.measure(0.0).clear_fraction
        starts, directions, lengths = (a.copy() for a in channel._rays)
        alone = sum(channel._geoms_clear(starts[i], directions[i], float(lengths[i]))
                    and not segment_hits_spheres(starts[i], directions[i], lengths[i],
                                                 *channel.spheres) for i in range(7))
        assert measured == alone / 7.0
        fractions.add(measured)
    assert len(fractions) > 3  # some rays blocked, some not


def test_an_env_reset_reuses_the_response_tables_which_equal_fresh_ones():
    import numpy as np

    from uwoc_mj.api.env import AlignEnv
    from uwoc_mj.tracking.supervisor import ResponseTable

    env = AlignEnv(duration_s=1.0)
    env.reset(seed=1)
    first = env._loop.receiver.pointing.supervisor
    env.reset(seed=2)
    second = env._loop.receiver.pointing.supervisor
    assert first is not second  # a new episode's supervisor ...
    assert second.table is first.table  # ... on the same tables
    response = env._loop.receiver.pointing.context.response
    fresh = ResponseTable(response.__wrapped__, float(first.table.theta[-1]))
    np.testing.assert_array_equal(second.table.values, fresh.values)
    np.testing.assert_array_equal(second.table.theta, fresh.theta)
    assert not second.table.values.flags.writeable


def test_the_envs_rewards_are_link_reward_of_its_trace_rows():
    import numpy as np

    from uwoc_mj.api.env import AlignEnv, link_reward

    env = AlignEnv(duration_s=2.0, privileged=True)
    env.reset(seed=4)
    rewards, observations = [], []
    for k in range(19):
        obs, reward, _, _, info = env.step(np.array([0.3, -0.2]) * (-1) ** k)
        rewards.append(reward)
        observations.append(obs)
    columns = env.trace.columns()
    expected = link_reward(columns, env.rate_limit, env.effort_weight)[1:20]
    assert rewards == [float(r) for r in expected]  # bit for bit
    assert all(np.isfinite(o).all() for o in observations)


def test_a_local_sweep_worker_reuses_its_world_with_the_same_traces(tmp_path):
    import dataclasses

    from uwoc_mj import runner, sweep

    base = scenario(duration_s=1.0, seed=1)
    first, second = base, dataclasses.replace(base, seed=2)
    sweep._one(first, str(tmp_path / "a"))
    world = sweep._world
    sweep._one(second, str(tmp_path / "b"))
    assert sweep._world is world  # compiled once for both
    runner.run_scenario(second, tmp_path / "fresh")  # its own world
    assert (tmp_path / "b" / "trace.csv").read_bytes() == \
        (tmp_path / "fresh" / "trace.csv").read_bytes()
    other = dataclasses.replace(base, physics=dataclasses.replace(base.physics,
                                                                  timestep_s=0.001))
    sweep._one(other, str(tmp_path / "c"))
    assert sweep._world is not world  # another world: compiled for it


def test_the_vector_env_steps_each_world_as_its_own_env_and_resets_it_next_step():
    import gymnasium as gym
    import numpy as np

    import uwoc_mj  # noqa: F401 - registers the environments
    from uwoc_mj.api.env import AlignEnv

    vec = gym.make_vec("uwoc_mj/Align-v1", num_envs=3, vectorization_mode="vector_entry_point",
                       duration_s=0.5)
    alone = [AlignEnv(duration_s=0.5) for _ in range(3)]
    obs, _ = vec.reset(seed=7)
    expected = np.stack([env.reset(seed=7 + i)[0] for i, env in enumerate(alone)])
    np.testing.assert_array_equal(obs, expected)
    rng = np.random.default_rng(0)
    for _ in range(4):  # 0.5 s: 5 control periods, the episode's 4 steps
        actions = rng.uniform(-1, 1, (3, 2))
        obs, rewards, terminated, truncated, info = vec.step(actions)
        steps = [env.step(a) for env, a in zip(alone, actions, strict=True)]
        np.testing.assert_array_equal(obs, np.stack([s[0] for s in steps]))
        np.testing.assert_array_equal(rewards, [s[1] for s in steps])
        np.testing.assert_array_equal(truncated, [s[3] for s in steps])
        assert list(info["control_step"]) == [s[4]["control_step"] for s in steps]
    assert truncated.all() and not terminated.any()
    obs, rewards, _, truncated, info = vec.step(np.zeros((3, 2)))  # the next: a reset
    assert not truncated.any() and np.all(rewards == 0.0)
    assert list(info["control_step"]) == [0, 0, 0]
    vec.close()


def test_a_world_reused_after_a_wave_driven_run_runs_the_same_bit_for_bit():
    # The drift sets the model's current every period and the compiled hydrodynamics carry
    # the start's accelerations into the first step: a reused world (sweeps, the run's own
    # check) starts from the water as compiled, so its trace is a fresh world's.
    from uwoc_mj.resources import find_scenario
    from uwoc_mj.runner import Run
    from uwoc_mj.scenario import load

    s = load(find_scenario("bluerov2_waves")).with_({"duration_s": 0.6})
    first = Run(s)
    first.simulate()
    again = Run(s, world=first.world)
    again.simulate()
    assert first.trace.rows == again.trace.rows == 6
    assert np.array_equal(first.trace.filled, again.trace.filled, equal_nan=True)
