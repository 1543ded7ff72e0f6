"""``uwoc_mj/Align-v1``: the alignment loop as a Gymnasium task, for learned pointing controllers.

One episode is one scenario run (``scenario=``, by default ``scenarios/narrow_link.toml``: a
narrow link that a gimbal held still loses; ``duration_s`` sets its length, 30 s: 299 steps).
It wraps the same world and loop as ``uwoc-mj run`` (``runner.Run``, ``sim/loop.py``): every
``step`` advances one control period, stepped as the loop's run steps it (the physics step
that carries the tick split around it, ``ClosedLoop.step_across``: the loop's compiled
stepping, no control callback; MuJoCo's warning handler and profiling timer set for the step
and put back before it returns, so other MuJoCo code can run in between as it would).
docs/learning.md documents the task, with measured returns.

Action (``Box(-1, 1)``, one per controlled axis, as Gymnasium's MuJoCo v5 tasks normalise
theirs): the gimbal's rate command as a fraction of its rate limit (``action_unit="rad_s"``:
in rad/s within +-the limit, as ``uwoc_mj/Align-v0`` has it), held over the control period
after the next tick, as the built-in loop's commands are (eq. 6: a one-period computational
delay). A command beyond the limit is clipped to it, as the actuator would
(``info["action_clipped"]`` says so). One that is not n_axes finite numbers (a NaN from a
diverging policy, a wrong shape) is refused: with ``refused_action="hold"`` (the default) the
rate command in force stays in force for the period, as a servo ignores a malformed command, the
step goes on and ``info["action_refused"]`` says why (a UserWarning too, once per place);
with ``refused_action="raise"`` it is a UserInputError before anything moves, and the episode
goes on after it. Hold is the default because Gymnasium's AsyncVectorEnv shuts down a worker
whose ``step`` raised, for good (every later call fails with ``'NoneType' object has no
attribute 'send'``): an exception cannot leave a vector environment usable. The built-in
estimator still runs (and is told the applied command), so ``observe_estimate=True`` can give
a policy its state.

Observation (``Box``, float64; names in :attr:`AlignEnv.observation_names`, docs/learning.md's
table): what the receiver really has: the detector reading V_d (and the quadrant signals with a
quadrant detector), the scan stage's angles (rad), the gimbal's angles (rad, in its encoder's
counts) and rates (rad/s, in its velocity units, as the servo reports them:
``[receiver.gimbal]``), and the rate command in force (rad/s, as sent), per controlled axis;
with ``observe_estimate`` the estimator's x1 (V), phi (rad) and phi rate (rad/s) per axis.
Ground truth only with ``privileged=True``: then in ``info["truth"]`` (phi, tilt, distance,
emission angle, x1, line of sight), or in the observation too with
``privileged="observation"``.

Reward, per step (:func:`link_reward`, computed from the trace row the step ends on): the
received power relative to aligned, 10^(-pointing_loss/10) (0 when the line of sight is
blocked), minus ``effort_weight`` times the sum over axes of (rate command as sent / rate
limit)^2. It is 1 for a perfectly aligned, motionless gimbal.

An episode ends truncated after its last control period; a ``step`` after that raises
``gymnasium.error.ResetNeeded`` (Gymnasium's contract: reset after ``terminated`` or
``truncated``; its vector environments do so themselves), instead of stepping past the trace it
scores. A ``step`` or ``render`` before the first ``reset`` raises it too, as Gymnasium's
OrderEnforcing wrapper would: the task is registered without that wrapper
(``order_enforce=False``), its checks being the environment's own.

Starts (``reset``): each episode draws, from the environment's generator, the gimbal's start
error (uniform within +-``start_error_deg`` per controlled axis, added to the scenario's
``receiver.initial_pan_deg`` / ``initial_tilt_deg``) and the transmitter's start position
(uniform within +-``placement_noise_m`` per axis around ``transmitter.position_m``), and the
seed of the loop's own generator (noise, drift, fading); ``reset(seed=N)`` makes all three
reproducible, and the loop's seed is N itself for N < 2**32 (the scenario's ``seed`` range);
a larger seed, which Gymnasium accepts, gives the loop a 32-bit seed derived from N
(:func:`loop_seed`: numpy's SeedSequence hash of N, the same on every machine).
``options={"start_error_deg": [...], "tx_offset_m": [x, y, z]}`` sets a start instead of
drawing it. :attr:`AlignEnv.scenario` is the episode's resolved Scenario and
:attr:`AlignEnv.episode_seed` its seed:
``uwoc_mj.simulate(env.unwrapped.scenario, seed=env.unwrapped.episode_seed)`` runs the
scenario's own tracker and controller on the same episode.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from uwoc_mj.api.library import ScenarioSource, load_scenario
from uwoc_mj.errors import UserInputError
from uwoc_mj.optics.receivers import RECEIVERS
from uwoc_mj.resources import optional_extension
from uwoc_mj.runner import Run
from uwoc_mj.scenario import (
    Receiver,
    Scenario,
    Transmitter,
    elevation_deg,
    tilt_beyond_stop,
    with_dotted,
)
from uwoc_mj.shapes import DEG
from uwoc_mj.sim.loop import ClosedLoop
from uwoc_mj.sim.mujoco_log import WarningLog, timer_callback
from uwoc_mj.sim.trace import COLUMN, LINK_STATES
from uwoc_mj.sim.world import World

ENV_ID = "uwoc_mj/Align-v1"
#: The task's link (scenarios/narrow_link.toml).
DEFAULT_SCENARIO = "narrow_link"
ACTION_UNITS = ("normalized", "rad_s")
REFUSED_ACTIONS = ("hold", "raise")
#: Seeds the loop (and the scenario's ``seed``) take: [0, 2**32).
SEED_LIMIT = 2**32
RESET_OPTIONS = ("start_error_deg", "tx_offset_m")
#: ``warning_handler``'s default: the step reads MuJoCo's handler and puts it back itself.
_OWN = object()
#: libmujoco's ``mjcb_time`` (sim/mujoco_log.py's ``timer_callback``), or None where the
#: library is not found: a step takes the profiling timer off while it steps.
_CLOCK = timer_callback()


def link_reward(columns, rate_limit_rad_s: float, effort_weight: float):
    """The reward of trace rows: received power relative to aligned (0 without line of sight)
    less ``effort_weight`` times the squared rate commands as sent, over the rate limit.
    ``columns``: trace columns by name (a :class:`uwoc_mj.Result`'s ``trace``, or one row as a
    mapping); numbers or arrays in, the same out. A step's reward is that of the row it ends
    on, so a library run scores as an episode would: ``link_reward(result.trace, ...)[1:]``
    are its steps' rewards."""
    power = 10.0 ** (-np.asarray(columns["pointing_loss_db"]) / 10.0)  # the loss is capped
    power = np.where(np.asarray(columns["los"]) > 0.5, power, 0.0)
    effort = ((np.asarray(columns["gimbal_rate_cmd_rad_s"]) / rate_limit_rad_s) ** 2
              + (np.asarray(columns["tilt_rate_cmd_rad_s"]) / rate_limit_rad_s) ** 2)
    return power - effort_weight * effort


def without_nan(obs: np.ndarray, total: float | None = None) -> np.ndarray:
    """``obs`` (one observation or a batch) with each NaN (no quadrant signal without light)
    made 0, in place; ``total``, the sum of its entries (theirs by default), tells whether
    there is one."""
    if total is None:
        total = _add_reduce(obs, None)
    if total != total:
        obs[obs != obs] = 0.0
    return obs


class _Action:
    """The loop's action hook: the agent's rate command in place of the controllers and the
    search. Asked for u, it answers the change of rate that makes the next period's rate the
    action (deg per period, eq. 6)."""

    def __init__(self, n_axes: int) -> None:
        self.target_deg = [0.0] * n_axes  # rate wanted over the period after the next tick

    def __call__(self, loop: ClosedLoop) -> list[float]:
        rate, target = loop.receiver.rate_deg, self.target_deg  # loop.gimbal_rate_deg
        if len(target) == 2:
            return [target[0] - rate[0], target[1] - rate[1]]
        return [target[0] - rate[0]]


class AlignEnv(gym.Env):
    """The receiver's gimbal as an agent (see the module docstring)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, scenario: ScenarioSource = DEFAULT_SCENARIO, *,
                 duration_s: float | None = None, observe_estimate: bool = False,
                 privileged: bool | str = False, effort_weight: float = 1e-3,
                 start_error_deg: float = 2.0, placement_noise_m: float = 0.2,
                 action_unit: str = "normalized", refused_action: str = "hold",
                 render_mode: str | None = None,
                 width: int = 640, height: int = 480, camera: str = "overview") -> None:
        s = load_scenario(scenario)
        if duration_s is not None:
            s = with_dotted(s, {"duration_s": duration_s}, where="AlignEnv(duration_s=)")
        _check_arguments(render_mode, observe_estimate, privileged, effort_weight, width,
                         height)
        _check_starts(start_error_deg, placement_noise_m, action_unit)
        if refused_action not in REFUSED_ACTIONS:
            raise UserInputError(f"refused_action: expected one of {', '.join(REFUSED_ACTIONS)}"
                                 f", got {refused_action!r}")
        self.refused_action = refused_action
        world = World(s)
        if s.link.length_m is not None:  # placed once by length; each episode's start from there
            s = with_dotted(world.scenario, {"link.length_m": None},
                            where="AlignEnv (link.length_m)")
            world = World(s)
        self.base_scenario = self.scenario = s
        self.render_mode = render_mode
        self.observe_estimate, self.privileged = bool(observe_estimate), privileged
        self.effort_weight = float(effort_weight)
        self.start_error_deg, self.placement_noise_m = start_error_deg, placement_noise_m
        self.action_unit = action_unit
        self._render_options = {"width": width, "height": height, "camera": camera}
        self.world = world
        self.n_axes = len(s.receiver.axes)
        self.quadrant = RECEIVERS.of(s.receiver.optics).has_quadrants
        m, ids = self.world.model, self.world.ids
        _check_camera(m, camera)
        self.rate_limit = float(m.actuator_ctrlrange[ids.act_pan, 1])
        #: rad/s per unit of action
        self.action_scale = self.rate_limit if action_unit == "normalized" else 1.0
        bound = self.rate_limit / self.action_scale
        self.action_space = spaces.Box(-bound, bound, (self.n_axes,), np.float64)
        self.observation_names = self._names()
        self.observation_space = spaces.Box(-np.inf, np.inf, (len(self.observation_names),),
                                            np.float64)
        self._loop: ClosedLoop | None = None
        self._renderer = None
        self.episode_seed = s.seed
        self._clipped = False
        self._refused = ""
        self._ended = False
        self._columns(ids)

    def _columns(self, ids) -> None:
        """Where a step reads what it returns, resolved once: trace columns (observation's,
        info's, reward's) and MjData indices (scan stage, gimbal rates)."""
        self._qpos, self._qvel = self.world.data.qpos, self.world.data.qvel
        self._plain_steps = self.world.steps_per_period - 1
        self._action_shape = (self.n_axes,)
        two = self.n_axes == 2
        head = ["v_d"] + (["qpd_pan", "qpd_tilt"] if self.quadrant else [])
        tail = ["gimbal_rate_cmd_rad_s"] + (["tilt_rate_cmd_rad_s"] if two else [])
        if self.observe_estimate:
            tail += ["x1_hat", "phi_hat_rad"] + (["tilt_hat_rad"] if two else [])
            tail += ["phi_rate_hat_rad_s"] + (["tilt_rate_hat_rad_s"] if two else [])
        if self.privileged == "observation":
            tail += [c for _, c in _TRUTH]
        reward = ["pointing_loss_db", "los", "gimbal_rate_cmd_rad_s", "tilt_rate_cmd_rad_s"]
        info = list(INFO_COLUMNS) + ([c for _, c in _TRUTH] if self.privileged else [])
        #: The columns a step reads from the row it ends on, in one read (:func:`observe`):
        #: the reward's, the info's, the observation's head (before the gimbal's) and tail;
        #: where each part ends in them.
        self._step_columns = tuple(COLUMN[name] for name in reward + info + head + tail)
        self._reward_end = len(reward)
        self._info_end = len(reward) + len(info)
        self._head_end = self._info_end + len(head)
        self._spans = (self._reward_end, self._info_end, self._head_end)
        self._gimbal_index = ((ids.scan_pan_qpos, ids.scan_tilt_qpos, ids.pan_dof, ids.tilt_dof)
                              if two else (ids.scan_pan_qpos, ids.pan_dof))
        self._n_obs = len(head) + len(self._gimbal_index) + (2 if two else 1) + len(tail)
        # MjData's arrays as the compiled read takes them (held once: the world's, for good).
        self._qpos_held, self._qvel_held = _hold(self._qpos, False), _hold(self._qvel, False)
        #: The info columns of the row the last step or reset ended on (floats).
        self._info_values: list[float] = []

    def _names(self) -> list[str]:
        axes = self.scenario.receiver.axes
        names = ["v_d"] + (["qpd_pan", "qpd_tilt"] if self.quadrant else [])
        names += [f"scan_{a}_rad" for a in axes] + [f"gimbal_{a}_rad" for a in axes]
        names += [f"gimbal_{a}_rate_rad_s" for a in axes]
        names += [f"rate_cmd_{a}_rad_s" for a in axes]
        if self.observe_estimate:
            names += ["x1_hat_v"] + [f"{a}_hat_rad" for a in axes]
            names += [f"{a}_rate_hat_rad_s" for a in axes]
        if self.privileged == "observation":
            names += [name for name, _ in _TRUTH]
        return names

    # ---- episode ------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._start(seed, options)
        return self._observation(), self._info()

    def _start(self, seed: int | None, options: dict | None, warning_handler=_OWN) -> None:
        """A new episode, up to its tick 0 (the first measurement and estimate);
        ``warning_handler`` as :meth:`_step_physics` takes it."""
        if seed is not None:
            self.episode_seed = loop_seed(int(seed))
        elif self._loop is not None:  # a new episode of the same scenario: a new draw
            self.episode_seed = int(self.np_random.integers(0, 2**32 - 1))
        self.scenario = self._episode_scenario(options)
        # place() leaves the episode's scenario on the world, so Run reuses it as it is.
        loop = Run(self.scenario, world=self.world.place(self.scenario),
                   seed=self.episode_seed).loop
        self._action = loop.action = _Action(self.n_axes)  # the agent searches, if it wants to
        self._loop = loop
        self._end = loop.receiver
        # Constant over the episode: the servo's reported rate unit, the encoder's reading.
        self._unit_rad_s = float(loop.receiver.servo.unit_rad_s or 0.0)  # 0: none
        self._encoder_rad = loop.receiver.encoder_rad
        self._warnings = self._warnings_previous = None  # the episode's WarningLog, and whom
        self._to_deg_per_period = loop.period_s / DEG
        loop.begin()
        self._clipped = False
        self._refused = ""
        self._ended = False
        self._step_physics(0, warning_handler)  # tick 0: the first measurement and estimate

    def _episode_scenario(self, options: dict | None) -> Scenario:
        """The base scenario with this episode's start: drawn, or as ``options`` set it."""
        options = {} if options is None else options
        if not isinstance(options, dict) or set(options) - set(RESET_OPTIONS):
            raise UserInputError(f"reset options: expected a dict with keys among "
                                 f"{', '.join(RESET_OPTIONS)}, got {options!r}")
        rng, base = self.np_random, self.base_scenario
        error = rng.uniform(-1.0, 1.0, self.n_axes) * self.start_error_deg
        offset = rng.uniform(-1.0, 1.0, 3) * self.placement_noise_m
        error = _option(options, "start_error_deg", self.n_axes, error)
        offset = _option(options, "tx_offset_m", 3, offset)
        position = [float(p + o) for p, o in zip(base.transmitter.position_m, offset,
                                                 strict=True)]
        pan = float(base.receiver.initial_pan_deg + error[0])
        tilt = (float(base.receiver.initial_tilt_deg + error[1]) if self.n_axes == 2
                else base.receiver.initial_tilt_deg)
        started = _started(base, position, pan, tilt)
        if started is not None:
            return started
        values = {"transmitter.position_m": position, "receiver.initial_pan_deg": pan}
        if self.n_axes == 2:
            values["receiver.initial_tilt_deg"] = tilt
        return with_dotted(base, values, where="AlignEnv.reset (the episode's start)")

    def step(self, action):
        truncated = self._advance(action, 3)
        obs = np.empty(self._n_obs)
        return obs, self._observe(obs, 0), False, truncated, self._info()

    def _advance(self, action, stacklevel: int, taken: bool = False,
                 warning_handler=_OWN) -> bool:
        """The step without its observation, reward and info (:meth:`_observe`): whether
        it truncated the episode. ``stacklevel``
        places a refused action's warning at the caller's caller; ``taken``: the caller has
        taken the action already (:meth:`_take`), and ``warning_handler`` is MuJoCo's
        warning handler as the caller read it, put back by the caller (:meth:`_step_physics`):
        the vector environment's, for its worlds in turn."""
        loop = self._loop
        if loop is None:  # as Gymnasium's OrderEnforcing says it (registered without it)
            raise gym.error.ResetNeeded("Cannot call env.step() before calling env.reset()")
        if self._ended:
            raise gym.error.ResetNeeded(
                f"step(): the episode ended (truncated at t = {self._info()['t_s']:g} s, its "
                f"last control period); call reset() to start the next one")
        # The common action (a float64 array of the action's shape) as floats; anything else
        # as _checked_action takes it.
        if not (taken or type(action) is np.ndarray and action.dtype is _FLOAT64 and
                action.shape == self._action_shape and self._take(action, 0)):
            try:
                wanted = self._checked_action(action)
            except UserInputError as error:
                if self.refused_action == "raise":
                    raise
                self._refused = str(error)
                warnings.warn(f"AlignEnv: {error}; the rate command in force is kept for this "
                              "period (info['action_refused'])", UserWarning,
                              stacklevel=stacklevel)
                self._clipped = False
            else:
                self._refused = ""
                limit = self.rate_limit
                a = [min(limit, max(-limit, rate)) for rate in wanted]
                self._clipped = a != wanted
                to_deg_per_period = self._to_deg_per_period
                self._action.target_deg = [rate * to_deg_per_period for rate in a]
        # u for the next tick is what the hook answered at this one: ask again now that the
        # action is known (the loop rewrites this tick's u in its trace row); _Action's
        # answer, written out.
        rate, target = self._end.rate_deg, self._action.target_deg
        loop.revise_command([target[0] - rate[0], target[1] - rate[1]] if len(target) == 2
                            else [target[0] - rate[0]])
        self._step_physics(self._plain_steps, warning_handler)
        truncated = loop.trace.rows >= loop.n_ticks
        self._ended = truncated
        return truncated

    def _take(self, values: np.ndarray, offset: int) -> bool:
        """The common action: the n_axes entries of ``values`` (a float64 array, flat: the
        action, or the vector environment's batch) from ``offset``, taken (:func:`act`: as
        :meth:`_checked_action` and the clip take them, in floats): True, else False (an
        entry not finite, or not a contiguous array): left to them."""
        got = act(values, offset, self.n_axes, self.action_scale, self.rate_limit,
                  self._to_deg_per_period)
        if got is None:
            return False
        self._action.target_deg, self._clipped = got
        self._refused = ""
        return True

    def _checked_action(self, action) -> list[float]:
        """The action as n_axes finite floats (times the action scale: rad/s); anything else
        is refused before the episode is touched (it stays usable)."""
        try:
            a = np.asarray(action, dtype=np.float64).ravel().tolist()
        except (TypeError, ValueError):
            a = None
        if a is None or len(a) != self.n_axes or not all(map(math.isfinite, a)):
            unit = ("fraction(s) of the rate limit" if self.action_unit == "normalized"
                    else "rate command(s) in rad/s")
            raise UserInputError(
                f"action: expected {self.n_axes} finite {unit} (the action space, within "
                f"+-{self.action_space.high[0]:g}), got {action!r}")
        scale = self.action_scale
        return [v * scale for v in a]

    def _step_physics(self, plain_steps: int, warning_handler=_OWN) -> None:
        """``plain_steps`` physics steps, the rest of the period after a tick, then the one
        that carries the next tick, as ``ClosedLoop.run`` steps them
        (``ClosedLoop.step_across``: the loop's compiled stepping where it is built, no
        control callback; ``step_tick`` alone when ``plain_steps`` is 0). MuJoCo's warnings
        are kept as a run keeps them (sim/mujoco_log.py's ``capturing``, written out here):
        no MUJOCO_LOG.TXT in the user's working directory, and a blow-up's error gives
        MuJoCo's own words; MuJoCo's profiling timer is off while it steps, as in a run
        (``untimed``, written out here: nothing reads ``MjData.timer``). Both are put back
        before control returns to the caller, whatever happens, so MuJoCo called between
        steps has the user's handler and timer. ``warning_handler``: MuJoCo's handler as the
        caller read it, which the caller puts back, the timer with it (by default read and
        put back here: the vector environment does it once for its worlds)."""
        loop = self._loop
        own = warning_handler is _OWN
        previous = mujoco.get_mju_user_warning() if own else warning_handler
        log = self._warnings
        if log is None or previous is not self._warnings_previous:  # one an episode, as a
            log = self._warnings = WarningLog(previous)  # run keeps one
            self._warnings_previous = previous
            loop.warning_log = log
        clock = _CLOCK if own else None
        mujoco.set_mju_user_warning(log)
        if clock is not None:
            timed, clock.value = clock.value, None
        try:
            if plain_steps:
                loop.step_across()
            else:
                loop.step_tick()
        finally:
            if own:
                mujoco.set_mju_user_warning(previous)
                if clock is not None:
                    clock.value = timed
        if loop.error is not None:
            raise loop.error

    def _observe(self, out: np.ndarray, offset: int) -> float:
        """The row the last step (or reset) ended on read out (:func:`observe`): the
        observation written into ``out`` (a float64 array, flat) from ``offset``, the info
        columns kept for :meth:`_info`; returns the step's reward."""
        loop = self._loop
        trace = loop.trace
        reward, self._info_values = observe(
            out, offset, trace.data, trace.rows - 1, self._step_columns, self._qpos_held,
            self._qvel_held, self._gimbal_index, self._unit_rad_s, self._encoder_rad(),
            self._spans, self.rate_limit, self.effort_weight)
        return reward

    # ---- what the agent sees --------------------------------------------------------------
    def _row(self) -> np.ndarray:
        loop = self._loop
        return loop.trace.data[loop.trace.rows - 1]

    def _observation(self) -> np.ndarray:
        """The observation of the row the last step (or reset) ended on, as a new array."""
        obs = np.empty(self._n_obs)
        self._observe(obs, 0)
        return obs

    def _info(self) -> dict:
        v = self._info_values  # INFO_COLUMNS' values, then the truth's
        info = {"t_s": v[T_S], "control_step": self._loop.trace.rows - 1,
                "pointing_loss_db": v[POINTING_LOSS], "received_power_w": v[RECEIVED_POWER],
                "in_view": v[IN_VIEW] > 0.5, "data_link_up": v[LINK_UP] > 0.5,
                "link_state": LINK_STATES[int(v[LINK_STATE])], "saturated": v[SATURATED] > 0.5,
                "action_clipped": self._clipped, "action_refused": self._refused}
        if self.privileged:
            info["truth"] = dict(zip(_TRUTH_NAMES, v[TRUTH_START:], strict=True))
        return info

    @property
    def trace(self):
        """The episode's trace so far (sim.loop.Trace: the rows trace.csv would have)."""
        return None if self._loop is None else self._loop.trace

    # ---- pictures ---------------------------------------------------------------------------
    def render(self):
        if self._loop is None:  # as Gymnasium's OrderEnforcing says it (registered without it)
            raise gym.error.ResetNeeded("Cannot call `env.render()` before calling `env.reset()`")
        if self.render_mode != "rgb_array":
            return None
        from uwoc_mj.outputs.video import FrameRenderer

        trace = self._loop.trace
        columns = trace.columns()
        d = self.world.data
        if self._renderer is None:  # framed on this frame's state, its GL context made once
            self._renderer = FrameRenderer(self.world.model, columns, **self._render_options,
                                           first_qpos=d.qpos.copy(),
                                           first_mocap_pos=d.mocap_pos.copy())
        self._renderer.trace = {k: np.asarray(v, dtype=float) for k, v in columns.items()}
        rgb = self._renderer.frame_rgb(d.qpos.copy(), float(d.time), trace.rows - 1,
                                       d.mocap_pos.copy(), self._loop.occluders.spheres)
        return rgb.copy()  # RGB, as Gymnasium expects; the renderer reuses its buffer

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def loop_seed(seed: int) -> int:
    """The loop's seed for ``reset(seed=seed)``: ``seed`` itself below 2**32, else a 32-bit
    seed derived from it by numpy's SeedSequence (a hash, the same on every machine)."""
    if 0 <= seed < SEED_LIMIT:
        return seed
    return int(np.random.SeedSequence(seed).generate_state(1, np.uint32)[0])


def _check_arguments(render_mode, observe_estimate, privileged, effort_weight, width,
                     height) -> None:
    """AlignEnv's own arguments, each refused with a UserInputError naming it."""
    if render_mode not in (None, "rgb_array"):
        raise UserInputError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")
    if not isinstance(observe_estimate, bool):
        raise UserInputError(f"observe_estimate: expected True or False, got "
                             f"{observe_estimate!r}")
    if privileged not in (False, True, "observation") or isinstance(privileged, int) and not \
            isinstance(privileged, bool):
        raise UserInputError(f"privileged: expected False, True or 'observation', got "
                             f"{privileged!r}")
    if isinstance(effort_weight, bool) or not isinstance(effort_weight, (int, float)) or not (
            math.isfinite(effort_weight) and effort_weight >= 0.0):
        raise UserInputError(f"effort_weight: expected a finite number >= 0, got "
                             f"{effort_weight!r}")
    for name, value in (("width", width), ("height", height)):
        if isinstance(value, bool) or not isinstance(value, int) or not 16 <= value <= 8192:
            raise UserInputError(f"{name}: expected a whole number of pixels in [16, 8192], "
                                 f"got {value!r}")


def _check_starts(start_error_deg, placement_noise_m, action_unit) -> None:
    for name, value, hi, unit in (("start_error_deg", start_error_deg, 30.0, "deg"),
                                  ("placement_noise_m", placement_noise_m, 1.0, "m")):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                0.0 <= value <= hi):
            raise UserInputError(f"{name}: expected a number of {unit} in [0, {hi:g}], got "
                                 f"{value!r}")
    if action_unit not in ACTION_UNITS:
        raise UserInputError(f"action_unit: expected one of {', '.join(ACTION_UNITS)}, got "
                             f"{action_unit!r}")


def _option(options: dict, key: str, size: int, drawn: np.ndarray) -> np.ndarray:
    """``options[key]`` as ``size`` finite numbers, or the drawn value without it."""
    if key not in options:
        return drawn
    try:
        value = np.asarray(options[key], dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        value = None
    if value is None or value.size != size or not np.all(np.isfinite(value)):
        raise UserInputError(f"reset options: {key}: expected {size} finite number(s), got "
                             f"{options[key]!r}")
    return value


def _check_camera(model, camera) -> None:
    names = [model.camera(i).name for i in range(model.ncam)]
    if not isinstance(camera, str) or camera not in names:
        raise UserInputError(f"camera: expected one of the model's cameras ({', '.join(names)}),"
                             f" got {camera!r}")


#: The dtype of the common action (a float64 array in the machine's byte order).
_FLOAT64 = np.dtype(np.float64)
_add_reduce = np.add.reduce  # an array's sum, one C call

#: Ground truth for ``privileged``: (name, trace column).
_TRUTH = (("phi_rad", "phi_rad"), ("tilt_rad", "tilt_rad"), ("distance_m", "d_m"),
          ("theta_rad", "theta_rad"), ("x1_v", "x1"), ("los", "los"))
_TRUTH_NAMES = tuple(name for name, _ in _TRUTH)
#: The trace columns a step's info reads from the row it ends on (``AlignEnv._info``'s and
#: ``AlignVectorEnv``'s infos), in the read's order; with ``privileged``, the truth's columns
#: (:data:`_TRUTH`) follow them from ``TRUTH_START``.
INFO_COLUMNS = ("t_s", "pointing_loss_db", "received_power_w", "in_view", "link_up",
                "link_state", "saturated")
#: Each info column's place in the read, by its name.
INFO_AT = {name: i for i, name in enumerate(INFO_COLUMNS)}
T_S, POINTING_LOSS, RECEIVED_POWER, IN_VIEW, LINK_UP, LINK_STATE, SATURATED = (
    INFO_AT["t_s"], INFO_AT["pointing_loss_db"], INFO_AT["received_power_w"],
    INFO_AT["in_view"], INFO_AT["link_up"], INFO_AT["link_state"], INFO_AT["saturated"])
TRUTH_START = len(INFO_COLUMNS)


def observe_python(out: np.ndarray, offset: int, data: np.ndarray, k: int,
                   index: tuple[int, ...], qpos: np.ndarray, qvel: np.ndarray,
                   gimbal: tuple[int, ...], unit: float, encoder: tuple[float, float],
                   spans: tuple[int, int, int], rate_limit: float, effort_weight: float
                   ) -> tuple[float, list[float]]:
    """A step read out of trace row ``k`` of ``data`` and MjData's ``qpos``, ``qvel``:
    the reference of the compiled ``observe`` (``env_module.c``, the same numbers bit for
    bit: tests/test_env_native.py). ``index``: the row's columns read, the reward's four, the
    info's, the observation's head and tail (``spans``: where the first three end). Writes the
    observation (observation_names' order) into ``out`` (float64, flat) from ``offset``: the
    head, the scan stage's angles (``qpos`` at ``gimbal``'s scan entries), the gimbal's angles
    as its encoders read them (``encoder``: pan, tilt) and its rates as the servo reports
    them (``qvel`` at ``gimbal``'s dof entries, in whole ``unit``s when ``unit`` is not 0:
    receiver.gimbal; exact when those are 0), the tail; each NaN (no quadrant signal without
    light) made 0. ``gimbal``: (scan pan, scan tilt, pan dof, tilt dof), or (scan pan, pan
    dof) with one axis. Returns the reward (:func:`link_reward`'s, in floats) and the info
    columns as floats."""
    read = data[k].take(index).tolist()
    reward_end, info_end, head_end = spans
    head, tail = read[info_end: head_end], read[head_end:]
    pan, tilt = encoder
    if len(gimbal) == 4:
        scan_pan, scan_tilt, pan_dof, tilt_dof = gimbal
        pan_rate, tilt_rate = qvel.item(pan_dof), qvel.item(tilt_dof)
        if unit:  # Servo.reported_rate's whole units, written out
            if pan_rate - pan_rate == 0.0:  # finite
                pan_rate = math.floor(pan_rate / unit + 0.5) * unit
            if tilt_rate - tilt_rate == 0.0:
                tilt_rate = math.floor(tilt_rate / unit + 0.5) * unit
        values = [*head, qpos.item(scan_pan), qpos.item(scan_tilt), pan, tilt, pan_rate,
                  tilt_rate, *tail]
    else:
        scan_pan, pan_dof = gimbal
        pan_rate = qvel.item(pan_dof)
        if unit and pan_rate - pan_rate == 0.0:
            pan_rate = math.floor(pan_rate / unit + 0.5) * unit
        values = [*head, qpos.item(scan_pan), pan, pan_rate, *tail]
    flat = out.reshape(-1)
    flat[offset: offset + len(values)] = without_nan(np.array(values, dtype=np.float64),
                                                     sum(values))
    loss, los, pan_cmd, tilt_cmd = read[:reward_end]
    power = 10.0 ** (-loss / 10.0) if los > 0.5 else 0.0
    pan_cmd, tilt_cmd = pan_cmd / rate_limit, tilt_cmd / rate_limit
    return (power - effort_weight * (pan_cmd * pan_cmd + tilt_cmd * tilt_cmd),
            read[reward_end: info_end])


def act_python(values: np.ndarray, offset: int, n: int, scale: float, limit: float,
               to_deg: float) -> tuple[list[float], bool] | None:
    """The ``n`` entries of ``values`` (a float64 array) from ``offset`` as the rate command a
    step takes: each times ``scale`` (rad/s), clipped to +-``limit``, then times ``to_deg``
    (deg per period), and whether any was clipped; None when one is not finite, or ``values``
    is not C-contiguous (as the compiled ``act`` cannot read it). The reference of the
    compiled ``act`` (``env_module.c``; tests/test_env_native.py)."""
    if not values.flags.c_contiguous:
        return None
    wanted = values.reshape(-1)[offset: offset + n].tolist()
    if len(wanted) != n:
        raise IndexError(f"act: {n} values from {offset} outside {values.size}")
    if not all(map(math.isfinite, wanted)):
        return None
    rates = [rate * scale for rate in wanted]
    sent = [min(limit, max(-limit, rate)) for rate in rates]
    return [rate * to_deg for rate in sent], sent != rates


#: The compiled read and action (``env_module.c``), or None when it is not built or was
#: built from another env_module.c; :func:`observe`, :func:`act` and :func:`_hold` are then
#: the Python references.
_native = optional_extension({}, "uwoc_mj.api._env", {"layout": 2})
observe = observe_python if _native is None else _native.observe
act = act_python if _native is None else _native.act
#: An array bound once for ``observe`` (py_buffer.h's held buffer), or the array itself.
_hold = (lambda array, writable: array) if _native is None else _native.hold


def _started(base: Scenario, position_m: list[float], pan_deg: float, tilt_deg: float
             ) -> Scenario | None:
    """``base`` with the transmitter at ``position_m`` and the gimbal's start angles, as
    ``with_dotted`` makes it (a field replaced, -0.0 read as 0.0) without rebuilding and
    checking the whole scenario: only the checks these keys enter (their ranges, the
    transmitter in the water, at least 0.5 m from the receiver and within the gimbal's tilt
    stops; scenario.py; a path's legs, which start at the position, are left to the loader).
    None when one fails: ``with_dotted`` then says which, in its words."""
    position = tuple(v + 0.0 for v in position_m)
    pan, tilt = pan_deg + 0.0, tilt_deg + 0.0
    if not (all(map(_POSITION_OK, position)) and _PAN_OK(pan) and _TILT_OK(tilt)
            and 0.0 < position[2] < base.water.surface_z_m
            and math.dist(position, base.receiver.position_m) >= 0.5
            and tilt_beyond_stop(elevation_deg(base.receiver.position_m, position), tilt) is None
            and not getattr(base.transmitter.drift, "waypoints_m", ())):
        return None
    return dataclasses.replace(
        base, transmitter=dataclasses.replace(base.transmitter, position_m=position),
        receiver=dataclasses.replace(base.receiver, initial_pan_deg=pan,
                                     initial_tilt_deg=tilt))


def _in_range(config: type, name: str):
    """A test of a number against the range of ``config``'s field ``name`` (inclusive, as
    config.param gives it), finite."""
    meta = config.__dataclass_fields__[name].metadata
    lo, hi, lo_open = meta["lo"], meta["hi"], meta["lo_open"]
    return lambda v: math.isfinite(v) and (lo < v if lo_open else lo <= v) and v <= hi


_POSITION_OK = _in_range(Transmitter, "position_m")
_PAN_OK = _in_range(Receiver, "initial_pan_deg")
_TILT_OK = _in_range(Receiver, "initial_tilt_deg")
