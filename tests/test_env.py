"""The Gymnasium environment: Gymnasium's own checker, the built-in LQR as a policy reproduces
the library's run of the episode's scenario, seeded resets (and their drawn starts) reproduce,
vector environments step as single ones do, the task's link is lost by a still gimbal and held
by the scenario's loop, and no control callback is left installed."""

import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import uwoc_mj
from uwoc_mj.errors import UserInputError
from uwoc_mj.tracking.control import DEFAULT_GAINS, lqr_gain


@pytest.mark.parametrize("env_id", ["uwoc_mj/Align-v1", "uwoc_mj/Align-v0"])
def test_import_registers_the_environments_and_gymnasiums_checker_passes(env_id):
    assert env_id in gym.envs.registry
    env = gym.make(env_id, duration_s=2.0, observe_estimate=True)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_v1_is_the_narrow_task_with_normalised_actions_and_v0_keeps_its_semantics():
    env = gym.make("uwoc_mj/Align-v1")
    task = env.unwrapped
    assert task.scenario.name == "narrow_link" and task.n_axes == 2
    assert env.action_space.low.tolist() == [-1.0, -1.0]
    assert env.action_space.high.tolist() == [1.0, 1.0]
    env.reset(seed=0)
    # The registered limit is the episode's own length: the scenario truncates there too.
    assert env.spec.max_episode_steps == uwoc_mj.MAX_EPISODE_STEPS == task._loop.n_ticks - 1
    steps, truncated = 0, False
    while not truncated:
        _, _, terminated, truncated, _ = env.step(np.zeros(2))
        assert not terminated
        steps += 1
    assert steps == uwoc_mj.MAX_EPISODE_STEPS
    assert task._loop.trace.rows == task._loop.n_ticks  # truncated by the scenario as well
    env.close()
    old = gym.make("uwoc_mj/Align-v0", duration_s=1.0)
    assert old.spec.max_episode_steps is None and old.unwrapped.scenario.name == "default"
    assert old.action_space.high[0] == old.unwrapped.rate_limit == 4.8
    old.reset(seed=3)
    start = old.unwrapped.scenario
    assert start.receiver.initial_pan_deg == uwoc_mj.load_scenario("default") \
        .receiver.initial_pan_deg  # v0: a fixed start
    old.close()


def test_the_built_in_lqr_as_a_policy_reproduces_the_library_run_of_the_episode():
    duration = 10.0
    env = uwoc_mj.AlignEnv("default", duration_s=duration, observe_estimate=True)
    names = env.observation_names
    k1, k2 = lqr_gain(DEFAULT_GAINS["lqr"]["q_diag"], DEFAULT_GAINS["lqr"]["r"])
    period = env.scenario.controller.period_s
    deg = math.pi / 180.0
    obs, _ = env.reset(seed=0)
    start = env.scenario  # the episode's: a drawn start error and placement
    base = env.base_scenario
    assert start.receiver.initial_pan_deg != base.receiver.initial_pan_deg
    assert start.transmitter.position_m != base.transmitter.position_m
    assert abs(start.receiver.initial_pan_deg - base.receiver.initial_pan_deg) <= 2.0
    assert max(abs(a - b) for a, b in zip(start.transmitter.position_m,
                                          base.transmitter.position_m, strict=True)) <= 0.2
    truncated = False
    while not truncated:
        phi_deg = obs[names.index("pan_hat_rad")] / deg
        rate_deg = obs[names.index("pan_rate_hat_rad_s")] * period / deg
        u = -(k1 * phi_deg + k2 * rate_deg)  # deg per period per period, as control.py
        rate_now = obs[names.index("rate_cmd_pan_rad_s")]
        obs, _, _, truncated, _ = env.step([(rate_now + u * deg / period) / env.rate_limit])
    cli = uwoc_mj.simulate(env.scenario, seed=env.episode_seed)
    mine = env.trace.column("phi_rad")
    assert mine.size == cli.trace.rows
    # The same loop; only the policy's rad/s round trip differs, in the last bits.
    assert np.allclose(mine, cli.trace["phi_rad"], atol=1e-9, rtol=0)
    assert np.max(np.abs(np.degrees(mine))) > 5.0  # the gimbal moved: this compares a loop
    # u of the last row is the one no step followed (the episode ended there).
    assert np.allclose(env.trace.column("u")[:-1], cli.trace["u"][:-1], atol=1e-9, rtol=0)


def test_seeded_resets_reproduce_and_the_callback_is_never_left_installed():
    env = uwoc_mj.AlignEnv("tracking_sway", duration_s=3.0, privileged=True)
    runs, starts = [], []
    for _ in range(2):
        obs, info = env.reset(seed=7)
        seen = [obs]
        for i in range(10):
            obs, reward, _, _, info = env.step([0.05 * math.sin(i)])
            assert mujoco.get_mjcb_control() is None  # other MuJoCo code may run in between
            seen.append(obs)
        runs.append(np.array(seen))
        starts.append(env.scenario)
    assert np.array_equal(runs[0], runs[1]) and starts[0] == starts[1]
    assert set(info["truth"]) >= {"phi_rad", "distance_m", "los"}
    assert 0.0 < reward <= 1.0
    env.reset(seed=8)
    assert env.scenario != starts[0]  # another seed, another start
    obs8, _, _, _, _ = env.step([0.0])
    assert not np.array_equal(obs8, runs[0][1])
    env.reset()  # unseeded after seeded: the next draw of the seeded generator
    assert env.scenario not in starts and env.episode_seed != 8


def test_reset_options_set_the_start_and_bad_ones_are_refused_naming_them():
    env = uwoc_mj.AlignEnv("narrow_link", duration_s=1.0)
    base = env.base_scenario
    env.reset(seed=0, options={"start_error_deg": [0.0, 0.0], "tx_offset_m": [0.0, 0.0, 0.0]})
    assert env.scenario == base
    env.reset(seed=0, options={"start_error_deg": [1.5, -0.5]})
    assert env.scenario.receiver.initial_pan_deg == base.receiver.initial_pan_deg + 1.5
    assert env.scenario.receiver.initial_tilt_deg == base.receiver.initial_tilt_deg - 0.5
    # The gimbal starts that far off: the true misalignment says so (to the scan's offset).
    first = env.trace.column("phi_rad")[0], env.trace.column("tilt_rad")[0]
    assert np.degrees(first) == pytest.approx([base.receiver.initial_pan_deg + 1.5,
                                               base.receiver.initial_tilt_deg - 0.5], abs=0.05)
    for options, key in (({"start_error": [1, 1]}, "start_error_deg"),
                         ({"start_error_deg": [1.0]}, "start_error_deg"),
                         ({"tx_offset_m": [0, float("nan"), 0]}, "tx_offset_m"),
                         ({"tx_offset_m": "far"}, "tx_offset_m")):
        with pytest.raises(UserInputError, match=key):
            env.reset(options=options)


def test_rgb_array_frames_come_from_the_video_renderer(backend):
    env = uwoc_mj.AlignEnv("default", duration_s=1.0, render_mode="rgb_array", width=160,
                           height=120)
    env.reset(seed=0)
    env.step([0.0])
    frame = env.render()
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8 and frame.std() > 5
    env.close()


def test_bad_actions_and_modes():
    env = uwoc_mj.AlignEnv("default", duration_s=1.0)
    with pytest.raises(gym.error.ResetNeeded, match="reset"):
        env.step([0.0])
    with pytest.raises(ValueError, match="render_mode"):
        uwoc_mj.AlignEnv("default", render_mode="human")


@pytest.mark.parametrize("action", [[float("nan")], None, "fast", [0.1, 0.2], [float("inf")],
                                    [[0.1, 0.2]], object()])
def test_a_bad_action_is_refused_naming_it_and_the_episode_goes_on(action):
    env = uwoc_mj.AlignEnv("default", duration_s=2.0, refused_action="raise")
    env.reset(seed=1)
    first = env.step([0.01])
    with pytest.raises(UserInputError, match="action: expected 1 finite"):
        env.step(action)
    assert env.trace.rows == 2  # nothing moved
    obs, reward, _, _, info = env.step([0.01])
    assert np.all(np.isfinite(obs)) and math.isfinite(reward) and env.trace.rows == 3
    # The same as an episode that never saw the bad action.
    clean = uwoc_mj.AlignEnv("default", duration_s=2.0)
    clean.reset(seed=1)
    clean.step([0.01])
    np.testing.assert_array_equal(clean.step([0.01])[0], obs)
    assert first[4]["action_clipped"] is False


@pytest.mark.parametrize("action", [[float("nan")], None, [0.1, 0.2], [float("-inf")]])
def test_a_refused_action_holds_the_command_in_force_and_says_why(action):
    env = uwoc_mj.AlignEnv("default", duration_s=2.0)
    env.reset(seed=1)
    env.step([0.01])
    with pytest.warns(UserWarning, match="action: expected 1 finite"):
        obs, reward, _, _, info = env.step(action)
    assert "action: expected 1 finite" in info["action_refused"]
    assert env.trace.rows == 3 and math.isfinite(reward)
    # The same as an episode that repeated the command in force.
    held = uwoc_mj.AlignEnv("default", duration_s=2.0)
    held.reset(seed=1)
    held.step([0.01])
    again = held.step([0.01])
    np.testing.assert_array_equal(again[0], obs)
    assert again[1] == reward and again[4]["action_refused"] == ""
    _, _, _, _, info = env.step([0.01])
    assert info["action_refused"] == ""


def test_a_refused_action_leaves_an_async_vector_environment_usable():
    """Gymnasium's AsyncVectorEnv shuts a worker down for good when its step raises."""
    envs = gym.vector.AsyncVectorEnv(
        [lambda: gym.make("uwoc_mj/Align-v1", duration_s=1.0)] * 2)
    try:
        envs.reset(seed=3)
        bad = np.zeros((2, 2))
        bad[0, 0] = np.nan
        _, rewards, _, _, infos = envs.step(bad)
        assert "action: expected 2 finite" in infos["action_refused"][0]
        assert infos["action_refused"][1] == ""
        assert np.all(np.isfinite(rewards))
        for _ in range(3):
            _, rewards, _, _, infos = envs.step(np.zeros((2, 2)))
            assert np.all(np.isfinite(rewards)) and not any(infos["action_refused"])
    finally:
        envs.close()


def test_a_step_after_truncation_asks_for_a_reset():
    env = uwoc_mj.AlignEnv("default", duration_s=0.3)  # ticks at 0, 0.1, 0.2 s
    env.reset(seed=0)
    steps = 1
    while not env.step([0.0])[3]:
        steps += 1
    rows = env.trace.rows
    with pytest.raises(gym.error.ResetNeeded, match="call reset"):
        env.step([0.0])
    assert env.trace.rows == rows and steps == rows - 1
    env.reset(seed=0)
    assert env.step([0.0])[3] is False


def test_a_seed_beyond_32_bits_is_reduced_to_one_the_library_runs():
    env = uwoc_mj.AlignEnv("default", duration_s=0.3)
    big = 2**32 + 5
    first, _ = env.reset(seed=big)
    seed = env.episode_seed
    assert 0 <= seed < 2**32 and seed != 5
    assert np.array_equal(env.reset(seed=big)[0], first) and env.episode_seed == seed
    assert env.reset(seed=2**32 - 1)[1] is not None and env.episode_seed == 2**32 - 1
    env.reset(seed=big)
    result = uwoc_mj.simulate(env.scenario, seed=env.episode_seed)
    assert result.metrics["seed"] == seed


def test_an_action_beyond_the_rate_limit_is_clipped_and_says_so():
    env = uwoc_mj.AlignEnv("default", duration_s=2.0)
    env.reset(seed=0)
    _, reward_far, _, _, info = env.step([100.0])
    assert info["action_clipped"] is True
    at_limit = uwoc_mj.AlignEnv("default", duration_s=2.0)
    at_limit.reset(seed=0)
    _, reward_limit, _, _, info_limit = at_limit.step([1.0])
    assert info_limit["action_clipped"] is False and reward_far == reward_limit
    np.testing.assert_array_equal(env.trace.column("gimbal_rate_cmd_rad_s"),
                                  at_limit.trace.column("gimbal_rate_cmd_rad_s"))
    # 1 is the rate limit: the gimbal is sent its fastest rate (in whole velocity units).
    assert env.trace.column("gimbal_rate_cmd_rad_s")[1] == pytest.approx(env.rate_limit,
                                                                          abs=0.025)


@pytest.mark.parametrize(("key", "value"), [
    ("effort_weight", float("nan")), ("effort_weight", -1.0), ("effort_weight", "1"),
    ("privileged", "yes"), ("privileged", 1), ("observe_estimate", "yes"), ("width", 0),
    ("height", 10.5), ("camera", "nope"), ("render_mode", "human"),
    ("start_error_deg", -1.0), ("start_error_deg", "2"), ("start_error_deg", 45.0),
    ("placement_noise_m", 5.0), ("placement_noise_m", True), ("action_unit", "deg_s"),
    ("refused_action", "ignore")])
def test_bad_arguments_are_refused_naming_them(key, value):
    with pytest.raises(UserInputError, match=key):
        uwoc_mj.AlignEnv("default", duration_s=1.0, **{key: value})


def test_closed_environments_leave_no_mujoco_state_behind():
    """make, reset, step and close, many times: no model or data of a closed environment
    stays alive (each holds its own MjModel and MjData), and Python's own allocations do not
    grow with the number of cycles."""
    import gc
    import tracemalloc

    def cycle(i):
        env = gym.make("uwoc_mj/Align-v1", duration_s=1.0)
        env.reset(seed=i)
        env.step(env.action_space.sample())
        env.close()

    def alive():
        gc.collect()
        return sum(isinstance(o, (mujoco.MjData, mujoco.MjModel)) for o in gc.get_objects())

    cycle(0)
    before = alive()
    tracemalloc.start()
    for i in range(3):
        cycle(i)
    gc.collect()
    early = tracemalloc.get_traced_memory()[0]
    for i in range(12):
        cycle(i)
    gc.collect()
    late = tracemalloc.get_traced_memory()[0]
    tracemalloc.stop()
    assert alive() == before
    assert late - early < 200_000, (early, late)  # bytes: no growth per cycle


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_vector_environments_step_as_single_ones_do(mode):
    envs = gym.make_vec("uwoc_mj/Align-v1", num_envs=2, vectorization_mode=mode,
                        duration_s=1.0)
    actions = np.array([[0.01, -0.01], [-0.02, 0.0]])
    obs, _ = envs.reset(seed=[5, 6])
    seen = [obs]
    for _ in range(3):
        obs, rewards, _, _, _ = envs.step(actions)
        seen.append(obs)
    envs.close()
    for i, seed in enumerate((5, 6)):
        env = gym.make("uwoc_mj/Align-v1", duration_s=1.0)
        alone = [env.reset(seed=seed)[0]]
        for _ in range(3):
            obs, reward, _, _, _ = env.step(actions[i])
            alone.append(obs)
        env.close()
        np.testing.assert_array_equal(np.array(seen)[:, i], np.array(alone))
        assert rewards[i] == reward


def test_the_observation_holds_only_what_the_receiver_measures():
    env = uwoc_mj.AlignEnv("narrow_link", duration_s=1.0, observe_estimate=True)
    measured = {"v_d", "qpd_pan", "qpd_tilt"}
    for axis in ("pan", "tilt"):
        measured |= {f"scan_{axis}_rad", f"gimbal_{axis}_rad", f"gimbal_{axis}_rate_rad_s",
                     f"rate_cmd_{axis}_rad_s", f"{axis}_hat_rad", f"{axis}_rate_hat_rad_s"}
    assert set(env.observation_names) == measured | {"x1_hat_v"}
    # The transmitter elsewhere, the gimbal started pointed at it as before: the first
    # observation (before any noise-free difference in range) is the same but for the
    # gimbal's angles and the signal, nothing tells where the transmitter is but the gimbal.
    names = env.observation_names
    obs_a, _ = env.reset(seed=0, options={"tx_offset_m": [0.0, 0.0, 0.0],
                                          "start_error_deg": [0.0, 0.0]})
    obs_b, _ = env.reset(seed=0, options={"tx_offset_m": [0.0, 0.3, 0.0],
                                          "start_error_deg": [0.0, 0.0]})
    assert obs_b[names.index("gimbal_pan_rad")] > obs_a[names.index("gimbal_pan_rad")] + 0.05
    assert len(obs_a) == len(names)


def test_the_tasks_link_is_lost_by_a_still_gimbal_and_held_by_the_scenarios_loop():
    """The default task is worth learning: on the same episode a gimbal held still earns much
    less than the scenario's own tracker and controller; and the library's run of the episode
    scores, by link_reward, what the environment's steps would."""
    from uwoc_mj.api.env import link_reward

    env = gym.make("uwoc_mj/Align-v1")
    task = env.unwrapped
    env.reset(seed=11)
    still, done = [], False
    while not done:
        _, reward, terminated, truncated, _ = env.step(np.zeros(2))
        still.append(reward)
        done = terminated or truncated
    # The step rewards are link_reward of the trace's rows after the first (to the last bit
    # that numpy's vectorised power may round otherwise than its scalar one).
    np.testing.assert_allclose(
        link_reward(task.trace.columns(), task.rate_limit, task.effort_weight)[1:], still,
        rtol=1e-15, atol=1e-16)
    loop = uwoc_mj.simulate(task.scenario, seed=task.episode_seed)
    held = link_reward(loop.trace, task.rate_limit, task.effort_weight)[1:]
    assert len(held) == len(still) == uwoc_mj.MAX_EPISODE_STEPS
    # On this episode the loop loses the transmitter once, for 3 s (in view 0.90 of the time).
    assert np.mean(still) < 0.6 and np.mean(held) > 0.85
    assert np.mean(loop.trace["in_view"][1:]) > 0.85 > 0.6 > np.mean(task.trace.column(
        "in_view")[1:])
    env.close()


def test_a_world_is_placed_only_for_a_scenario_that_differs_in_its_start():
    import dataclasses

    env = uwoc_mj.AlignEnv("narrow_link", duration_s=1.0)
    base = env.base_scenario
    other = dataclasses.replace(base, water=dataclasses.replace(base.water, current_m_s=(0, 0, 0)))
    with pytest.raises(ValueError, match="start placement"):
        env.world.place(other)


def test_the_vector_envs_infos_are_what_gymnasiums_add_info_makes_world_by_world():
    """Batched a key at a time, the infos are the ones Gymnasium's ``_add_info`` builds world
    by world: the same keys in the same order, dtypes, values and masks, nested truth too."""
    from uwoc_mj.api.vector_env import AlignVectorEnv

    vec = AlignVectorEnv(num_envs=3, duration_s=0.3, privileged=True)
    vec.reset(seed=1)
    for _ in range(3):  # the last step resets world by world (its infos: reset's)
        _, _, _, _, info = vec.step(np.full((3, 2), 0.1))
        worlds = [{k: v for k, v in env._info().items()} for env in vec.envs]
        expected: dict = {}
        for i, one in enumerate(worlds):
            expected = vec._add_info(expected, one, i)
        _assert_same_infos(info, expected)
    vec.close()


def _assert_same_infos(got: dict, expected: dict) -> None:
    assert list(got) == list(expected)
    for key, value in expected.items():
        if isinstance(value, dict):
            _assert_same_infos(got[key], value)
        else:
            assert got[key].dtype == value.dtype and got[key].shape == value.shape, key
            assert got[key].tolist() == value.tolist(), key


def test_mujocos_timer_is_off_while_the_env_steps_and_back_when_it_returns():
    """MuJoCo's profiling timer (mjcb_time) is none inside every step and reset of the task
    and of the vector environment, and whatever the user had installed is back when control
    returns, a step that raised included: a clock of the user's own is called by the user's
    mj_step between env steps and never by the env's physics."""
    import ctypes

    from uwoc_mj.sim.mujoco_log import timer_callback

    timer = timer_callback()
    if timer is None:
        pytest.skip("libmujoco not found in the mujoco package")
    package = timer.value
    calls = []
    clock = ctypes.CFUNCTYPE(ctypes.c_double)(lambda: calls.append(1) or float(len(calls)))
    mine = ctypes.cast(clock, ctypes.c_void_p).value
    seen = []

    def watch(_loop, _k):
        seen.append(timer.value)

    env = gym.make("uwoc_mj/Align-v1", duration_s=2.0).unwrapped
    vec = gym.make_vec("uwoc_mj/Align-v1", num_envs=2, duration_s=0.3,
                       vectorization_mode="vector_entry_point")
    try:
        for installed in (package, mine):
            timer.value = installed
            env.reset(seed=1)
            env._loop.after_tick.append(watch)
            vec.reset(seed=2)
            for world in vec.unwrapped.envs:
                world._loop.after_tick.append(watch)
            for _ in range(4):  # the vector env autoresets its 3-step episodes
                env.step(env.action_space.sample())
                assert timer.value == installed
                vec.step(vec.action_space.sample())
                assert timer.value == installed
                for world in vec.unwrapped.envs:
                    if watch not in world._loop.after_tick:
                        world._loop.after_tick.append(watch)
            d = env.world.data
            before = len(calls)
            mujoco.mj_step(env.world.model, d)  # the user's own step between env steps
            assert (len(calls) > before) is (installed == mine)
        assert len(seen) >= 20 and set(seen) == {None}
        calls.clear()

        def fail(_loop, _k):
            raise RuntimeError("a tick that fails")

        env._loop.after_tick.append(fail)
        with pytest.raises(RuntimeError, match="a tick that fails"):
            env.step(env.action_space.sample())
        assert timer.value == mine and not calls  # put back; the env's physics never timed
    finally:
        timer.value = package
        env.close()
        vec.close()
