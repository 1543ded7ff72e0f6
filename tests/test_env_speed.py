"""The Gymnasium task's fast paths return what the plain ones did.

- Rollouts (the single environment with each observation option, the vector environment with
  its autoresets) digest to the values recorded from commit 5281aaa, whose step read the trace
  row value by value and whose reset rebuilt the scenario (observations, rewards, flags and
  infos, bit for bit), on the build and machine they were recorded on; a library run of the
  task's scenario, which no environment code touches, says whether this is that build.
- Every step's observation, info and reward are the plain formulas of the trace row and
  MjData (written out here as the environment had them), bit for bit.
- A reset's start scenario is the one ``with_dotted`` builds; one it would refuse still gets
  its error. A reset writes no scenario as TOML, and the vector environment builds no
  per-world info dicts. A step installs no control callback (the tick's physics step is split
  around it, as the loop's run steps it).
"""

import hashlib
import math
import warnings

import numpy as np
import pytest

import uwoc_mj
from uwoc_mj.api import env as env_module
from uwoc_mj.api.env import AlignEnv
from uwoc_mj.api.vector_env import AlignVectorEnv
from uwoc_mj.errors import UserInputError
from uwoc_mj.scenario import with_dotted
from uwoc_mj.sim.trace import COLUMN, LINK_STATES

#: sha256 of each rollout below, recorded from commit 5281aaa (the plain step and reset; Python
#: 3.11, numpy and MuJoCo of the development venv, x86-64), and of the library run that
#: fingerprints that build.
RECORDED = {
    "narrow_privileged": "26a5c69100103236951733a661d54f3399205bf1546d7d9e059afc742d58d566",
    "narrow_observation_estimate":
        "ab16823a8b48c90716a8856f974656851cca93009c64ca792003f2cedd0adfa0",
    "default_rad_s": "41961069f44ea361d8d9cdcb3271aed8c9d83c74b7ca3879e76276265dc17479",
    "vector": "2a2a26426783e0da4acb30077d3d563f6bd7f1b02eb0c1e46d699beced613be5",
}
#: sha256 of the library run of ``_fingerprint`` on the recording's build: the rollouts are
#: compared only where it matches. The tracker moves that run but not the rollouts (there the
#: agent steers), so a tracker change records this digest again and leaves RECORDED alone.
FINGERPRINT = "4b97f6685d7e4152aeba29bd81c55e7eb6bf0382a1261975b1fe3500ad0a476f"


def _single(kwargs: dict, steps: int, seed: int) -> str:
    """Digest of ``steps`` steps of random actions (every 37th refused: a NaN), resets after
    truncation, as the recording did."""
    env = AlignEnv(**kwargs)
    h = hashlib.sha256()
    obs, info = env.reset(seed=seed)
    h.update(obs.tobytes())
    h.update(repr(sorted(info.items())).encode())
    rng = np.random.default_rng(seed)
    for i in range(steps):
        a = rng.uniform(-1.3, 1.3, env.n_axes)
        if i % 37 == 5:
            a = np.array([np.nan, 0.0])[: env.n_axes]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            obs, r, te, tr, info = env.step(a)
        h.update(obs.tobytes())
        h.update(np.float64(r).tobytes())
        h.update(repr((te, tr, sorted(info.items()))).encode())
        if te or tr:
            obs, info = env.reset()
            h.update(obs.tobytes())
    env.close()
    return h.hexdigest()


def _vector(steps: int) -> str:
    """Digest of a vector environment of 3 worlds truncated every 7 steps (autoresets)."""
    vec = AlignVectorEnv(num_envs=3, duration_s=1.0, privileged=True, max_episode_steps=7)
    h = hashlib.sha256()
    obs, _ = vec.reset(seed=11)
    h.update(obs.tobytes())
    rng = np.random.default_rng(0)
    for _ in range(steps):
        obs, r, te, tr, info = vec.step(rng.uniform(-1, 1, (3, 2)))
        for array in (obs, r, te, tr):
            h.update(array.tobytes())
        for key in sorted(info):
            value = info[key]
            if isinstance(value, dict):
                for name in sorted(value):
                    h.update(name.encode())
                    h.update(np.asarray(value[name]).tobytes())
            else:
                h.update(key.encode())
                h.update(repr(np.asarray(value).tolist()).encode()
                         + str(np.asarray(value).dtype).encode())
    vec.close()
    return h.hexdigest()


def _fingerprint() -> str:
    trace = uwoc_mj.simulate("narrow_link", seed=3, duration_s=2.0).trace
    return hashlib.sha256(np.stack([trace[name] for name in trace]).tobytes()).hexdigest()


def test_rollouts_digest_as_recorded_from_the_plain_code():
    if _fingerprint() != FINGERPRINT:
        pytest.skip("another build or machine: its physics differ in the last bits from the "
                    "recording's (the next test checks the formulas on any build)")
    got = {"narrow_privileged": _single({"privileged": True}, 200, 3),
           "narrow_observation_estimate": _single(
               {"privileged": "observation", "observe_estimate": True, "duration_s": 5.0},
               120, 5),
           "default_rad_s": _single({"scenario": "default", "action_unit": "rad_s",
                                     "observe_estimate": True, "duration_s": 3.0}, 60, 7),
           "vector": _vector(40)}
    assert got == RECORDED


def _plain_observation(env: AlignEnv) -> np.ndarray:
    """The observation as the environment built it before (a list of numpy scalars)."""
    row, d, ids = env._row(), env.world.data, env.world.ids
    two = env.n_axes == 2
    obs = [row[COLUMN["v_d"]]]
    if env.quadrant:
        obs += [row[COLUMN["qpd_pan"]], row[COLUMN["qpd_tilt"]]]
    scan = [d.qpos[ids.scan_pan_qpos]] + ([d.qpos[ids.scan_tilt_qpos]] if two else [])
    pan, tilt = env._loop.encoder_rad()
    servo = env._loop.servo
    rates = [servo.reported_rate(d.qvel[ids.pan_dof])] + (
        [servo.reported_rate(d.qvel[ids.tilt_dof])] if two else [])
    cmd = [row[COLUMN["gimbal_rate_cmd_rad_s"]]] + (
        [row[COLUMN["tilt_rate_cmd_rad_s"]]] if two else [])
    obs += scan + [pan] + ([tilt] if two else []) + rates + cmd
    if env.observe_estimate:
        obs += [row[COLUMN["x1_hat"]], row[COLUMN["phi_hat_rad"]]]
        obs += [row[COLUMN["tilt_hat_rad"]]] if two else []
        obs += [row[COLUMN["phi_rate_hat_rad_s"]]]
        obs += [row[COLUMN["tilt_rate_hat_rad_s"]]] if two else []
    if env.privileged == "observation":
        obs += [row[COLUMN[c]] for _, c in env_module._TRUTH]
    return np.array([0.0 if v != v else v for v in obs], dtype=np.float64)


def _plain_info(env: AlignEnv) -> dict:
    row = env._row()
    info = {"t_s": float(row[COLUMN["t_s"]]), "control_step": env._loop.trace.rows - 1,
            "pointing_loss_db": float(row[COLUMN["pointing_loss_db"]]),
            "received_power_w": float(row[COLUMN["received_power_w"]]),
            "in_view": bool(row[COLUMN["in_view"]] > 0.5),
            "data_link_up": bool(row[COLUMN["link_up"]] > 0.5),
            "link_state": LINK_STATES[int(row[COLUMN["link_state"]])],
            "saturated": bool(row[COLUMN["saturated"]] > 0.5),
            "action_clipped": env._clipped, "action_refused": env._refused}
    if env.privileged:
        info["truth"] = {name: float(row[COLUMN[c]]) for name, c in env_module._TRUTH}
    return info


def _plain_reward(env: AlignEnv) -> float:
    row = env._row()
    power = 10.0 ** (-row[COLUMN["pointing_loss_db"]] / 10.0) if row[COLUMN["los"]] > 0.5 \
        else 0.0
    pan = row[COLUMN["gimbal_rate_cmd_rad_s"]] / env.rate_limit
    tilt = row[COLUMN["tilt_rate_cmd_rad_s"]] / env.rate_limit
    return float(power - env.effort_weight * (pan * pan + tilt * tilt))


def _same(got, expected) -> bool:
    """Equal, with the same types, NaN equal to NaN and signed zeros told apart."""
    if isinstance(expected, dict):
        return list(got) == list(expected) and all(_same(got[k], v) for k, v in expected.items())
    if isinstance(expected, float):
        return type(got) is float and (math.copysign(1.0, got) == math.copysign(1.0, expected)
                                       and (got == expected or got != got and
                                            expected != expected))
    return type(got) is type(expected) and got == expected


@pytest.mark.parametrize("kwargs", [
    {"privileged": True},
    {"privileged": "observation", "observe_estimate": True},
    {"scenario": "default", "observe_estimate": True, "action_unit": "rad_s"},
    {"scenario": "default", "duration_s": 4.0}])
def test_each_steps_observation_info_and_reward_are_the_plain_formulas(kwargs):
    env = AlignEnv(**{"duration_s": 8.0, **kwargs})
    rng = np.random.default_rng(1)
    obs, info = env.reset(seed=2)
    assert obs.tobytes() == _plain_observation(env).tobytes() and _same(info, _plain_info(env))
    truncated, steps = False, 0
    while not truncated:
        # Large actions (clipped), NaN (refused) and the gimbal held still (no light: NaN
        # quadrant signals) each come up.
        action = rng.uniform(-1.5, 1.5, env.n_axes) if steps % 20 < 10 else \
            np.zeros(env.n_axes)
        if steps % 23 == 4:
            action = [math.nan] * env.n_axes
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            obs, reward, _, truncated, info = env.step(action)
        assert obs.tobytes() == _plain_observation(env).tobytes(), steps
        assert _same(info, _plain_info(env)) and _same(reward, _plain_reward(env)), steps
        steps += 1
    assert steps == env._loop.n_ticks - 1


def test_a_reset_start_is_the_scenario_with_dotted_builds_and_a_bad_one_its_error():
    env = AlignEnv(duration_s=1.0)
    base = env.base_scenario
    for seed in range(20):
        env.reset(seed=seed)
        s = env.scenario
        values = {"transmitter.position_m": list(s.transmitter.position_m),
                  "receiver.initial_pan_deg": s.receiver.initial_pan_deg,
                  "receiver.initial_tilt_deg": s.receiver.initial_tilt_deg}
        assert s == with_dotted(base, values)
    # -0.0 is read as 0.0, as a file's value is.
    env.reset(seed=0, options={"start_error_deg": [-base.receiver.initial_pan_deg - 0.0, 0.0],
                               "tx_offset_m": [0.0, 0.0, 0.0]})
    assert math.copysign(1.0, env.scenario.receiver.initial_pan_deg) == 1.0
    # Out of range, out of the water, too close: the scenario's own errors, naming the key.
    for options, match in (
            ({"start_error_deg": [200.0, 0.0]}, "receiver.initial_pan_deg"),
            ({"start_error_deg": [0.0, 90.0]}, "receiver.initial_tilt_deg"),
            ({"tx_offset_m": [0.0, 0.0, -10.0]}, "transmitter.position_m: expected a point "
                                                  "in the water"),
            ({"tx_offset_m": [a - b for a, b in zip(base.receiver.position_m,
                                                     base.transmitter.position_m,
                                                     strict=True)]},
             "transmitter.position_m: expected at least 0.5 m")):
        with pytest.raises(UserInputError, match=match):
            env.reset(seed=0, options=options)


def test_a_reset_writes_no_scenario_as_toml(monkeypatch):
    from uwoc_mj import scenario as scenario_module
    from uwoc_mj.sim import world as world_module

    env = AlignEnv(duration_s=1.0)
    env.reset(seed=0)
    written = []
    dumps = scenario_module.dumps

    def counted(s):
        written.append(s.name)
        return dumps(s)

    monkeypatch.setattr(scenario_module, "dumps", counted)
    monkeypatch.setattr(world_module, "dumps", counted)
    for seed in range(3):
        env.reset(seed=seed)
    assert written == []


def test_the_vector_env_builds_no_per_world_info(monkeypatch):
    vec = AlignVectorEnv(num_envs=3, duration_s=0.3, privileged=True)
    vec.reset(seed=0)
    calls = []
    info = AlignEnv._info

    def counted(self):
        calls.append(self)
        return info(self)

    monkeypatch.setattr(AlignEnv, "_info", counted)
    for _ in range(4):  # the last resets each world
        vec.step(np.zeros((3, 2)))
    vec.close()
    assert calls == []


def test_a_step_installs_no_control_callback(monkeypatch):
    """The environment steps the tick's physics step as the loop's run does (mj_step1, the
    tick, mj_step2): MuJoCo's process-wide control callback is never set, by the single
    environment or the vector one (its digests above: the same numbers as the callback's)."""
    import mujoco

    installed = []
    install = mujoco.set_mjcb_control
    monkeypatch.setattr(mujoco, "set_mjcb_control",
                        lambda callback: (installed.append(callback), install(callback)))
    env = AlignEnv(duration_s=0.5)
    env.reset(seed=0)
    for _ in range(3):
        env.step(np.zeros(env.n_axes))
    vec = AlignVectorEnv(num_envs=2, duration_s=0.3, privileged=True)
    vec.reset(seed=0)
    for _ in range(4):  # the last resets each world
        vec.step(np.zeros((2, 2)))
    vec.close()
    assert installed == []


def test_the_vector_env_takes_its_worlds_actions_from_the_batch(monkeypatch):
    """A step of the vector environment takes each world's action from the batch itself (one
    compiled call per world on its row, ``env.act``: no per-world array, no per-world check of
    it); a world whose row is refused falls back to its array and says what the single
    environment says of it."""
    vec = AlignVectorEnv(num_envs=2, duration_s=1.0)
    vec.reset(seed=0)
    seen = []
    check = AlignEnv._checked_action
    monkeypatch.setattr(AlignEnv, "_checked_action",
                        lambda self, action: seen.append(action) or check(self, action))
    vec.step(np.array([[0.2, -0.1], [0.0, 0.3]]))
    assert seen == []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, _, _, _, info = vec.step(np.array([[0.2, -0.1], [np.nan, 0.3]]))
        assert len(seen) == 1
        single = AlignEnv(duration_s=1.0)
        single.reset(seed=0)
        _, _, _, _, one = single.step(np.array([np.nan, 0.3]))
    assert list(info["action_refused"]) == ["", one["action_refused"]]
    assert one["action_refused"].startswith("action: expected 2 finite")
    vec.close()


def test_gym_make_adds_no_order_enforcer_and_the_env_enforces_the_order():
    """The task is registered with ``order_enforce=False``: ``gym.make`` wraps it in the time
    limit and the checker only, and the environment itself raises Gymnasium's ResetNeeded for
    a step or a render before the first reset, as OrderEnforcing did."""
    import gymnasium as gym

    for env_id in ("uwoc_mj/Align-v1", "uwoc_mj/Align-v0"):
        env = gym.make(env_id, duration_s=0.3, render_mode="rgb_array")
        wrappers, inner = [], env
        while isinstance(inner, gym.Wrapper):
            wrappers.append(type(inner).__name__)
            inner = inner.env
        assert "OrderEnforcing" not in wrappers and "PassiveEnvChecker" in wrappers
        with pytest.raises(gym.error.ResetNeeded, match=r"env.step\(\) before calling"):
            env.step(np.zeros(env.action_space.shape))
        with pytest.raises(gym.error.ResetNeeded, match=r"env.render\(\)` before calling"):
            env.render()
        env.reset(seed=0)
        env.step(np.zeros(env.action_space.shape))
        env.close()
    assert gym.make("uwoc_mj/Align-v1", disable_env_checker=True).spec.order_enforce is False

