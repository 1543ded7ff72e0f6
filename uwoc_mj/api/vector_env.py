"""``uwoc_mj/Align-v1`` as a vector environment that steps N worlds per call.

``gymnasium.make_vec("uwoc_mj/Align-v1", num_envs=N, vectorization_mode="vector_entry_point",
**kwargs)`` makes an :class:`AlignVectorEnv`: N :class:`~uwoc_mj.api.env.AlignEnv` worlds
(each its own compiled model, with the keyword arguments of ``gym.make``), stepped one after
the other in this process by one ``step`` call, without the per-world wrappers and their
checks that ``SyncVectorEnv`` stacks on each (for PPO with many worlds on one process; on one
core the worlds share it). Observations, rewards and flags are stacked; infos are Gymnasium's
vector infos (a key's values in an array, ``_key`` the mask of the worlds that have it). A step
has each world take its row of the batch of actions and write its observation into its row of
the batch of observations (one compiled call each, ``env_module.c``'s ``act`` and
``observe``), returning its reward, and builds the infos from what each world read of its
trace row, a column at a time, with no per-world info dict (the same arrays as Gymnasium's
``_add_info`` world by world). A step that raises (a blow-up's PhysicsUnstable, a refused
action with ``refused_action="raise"``) leaves the worlds before the one that raised stepped:
reset before stepping again.

Episodes end as ``gym.make``'s do (truncated at the scenario's last control period, or after
``max_episode_steps``); a world whose episode ended is reset by the next ``step``, which
returns its first observation with reward 0 (Gymnasium's ``AutoresetMode.NEXT_STEP``).
``reset(seed=s)`` seeds world i with s + i (a list gives each its own seed).
"""

from __future__ import annotations

import mujoco
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from uwoc_mj.api.env import (
    _TRUTH_NAMES,
    IN_VIEW,
    LINK_STATE,
    LINK_UP,
    POINTING_LOSS,
    RECEIVED_POWER,
    SATURATED,
    T_S,
    TRUTH_START,
    AlignEnv,
)
from uwoc_mj.errors import UserInputError
from uwoc_mj.sim.mujoco_log import untimed
from uwoc_mj.sim.trace import LINK_STATES


class AlignVectorEnv(VectorEnv):
    """N worlds of :class:`~uwoc_mj.api.env.AlignEnv`, stepped together (module docstring)."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 1, max_episode_steps: int | None = None,
                 **kwargs) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise UserInputError(f"num_envs: expected a whole number >= 1, got {num_envs!r}")
        if kwargs.get("render_mode") is not None:
            raise UserInputError("render_mode: the vector environment does not render; "
                                 "make one world with gym.make to watch it")
        self.num_envs = num_envs
        self.envs = [AlignEnv(**kwargs) for _ in range(num_envs)]
        first = self.envs[0]
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(first.observation_space, num_envs)
        self.action_space = batch_space(first.action_space, num_envs)
        self.max_episode_steps = max_episode_steps
        self._steps = [0] * num_envs
        self._ended = [False] * num_envs
        self._obs = np.zeros(self.observation_space.shape, dtype=np.float64)
        self._rewards = np.zeros(num_envs, dtype=np.float64)  # filled by each step, copied out
        #: How many info columns a world reads of its row, and the infos' keys in
        #: ``AlignEnv._info``'s order (``truth`` last, with ``privileged``).
        self._info_span = (first._reward_end, first._info_end)
        self._n_obs = first._n_obs
        self._privileged = bool(first.privileged)
        self._info_keys = _INFO_KEYS + (("truth",) if self._privileged else ())
        self._masked_keys = _with_masks(self._info_keys)
        self._truth_keys = _with_masks(_TRUTH_NAMES)

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict | None = None):
        super().reset(seed=seed if isinstance(seed, int) else None)
        seeds = ([None] * self.num_envs if seed is None else
                 [seed + i for i in range(self.num_envs)] if isinstance(seed, int) else
                 list(seed))
        if len(seeds) != self.num_envs:
            raise UserInputError(f"reset(seed=): expected {self.num_envs} seeds, got "
                                 f"{len(seeds)}")
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        mask = [True] * self.num_envs if mask is None else [bool(m) for m in mask]
        infos: dict = {}
        self._obs = self._obs.copy()  # the last step returned the batch it keeps
        for i, env in enumerate(self.envs):
            if not mask[i]:
                continue
            self._obs[i], info = env.reset(seed=seeds[i], options=options or None)
            self._steps[i], self._ended[i] = 0, False
            infos = self._add_info(infos, info, i)
        return self._obs.copy(), infos

    def step(self, actions):
        actions = np.asarray(actions, dtype=np.float64)
        n, envs = self.num_envs, self.envs
        rewards = self._rewards
        truncated = [False] * n
        steps, ended, limit = self._steps, self._ended, self.max_episode_steps
        # Each world takes its row of the batch in one call (or its array where the row is not
        # n_axes finite numbers or the batch not of the action's shape).
        whole = actions.shape == self.action_space.shape
        n_axes = self.single_action_space.shape[0]
        # A new batch each step, each world's observation written into its row, kept once
        # the step is done (a reset copies it before writing a world's first observation
        # into it), so the batch returned is the one kept; the rewards are copied out.
        n_obs = self._n_obs
        obs = np.empty((n, n_obs))
        # What the infos read of each world, gathered in the same pass (one flat list of the
        # trace rows' info columns, then each world's control step, clip and refusal).
        flat, ticks, clipped, refused = [], [], [], []
        # MuJoCo's warning handler as the caller has it, read once for the worlds and put
        # back after them (each world's physics runs with its own WarningLog in place, a
        # world's reset too); MuJoCo's profiling timer off for them, put back with it.
        previous = mujoco.get_mju_user_warning()
        with untimed():
            try:
                for i in range(n):
                    env = envs[i]
                    if ended[i]:  # the episode ended at the last step: start the next
                        env._start(None, None, previous)
                        steps[i], ended[i] = 0, False
                        env._observe(obs, i * n_obs)
                        rewards[i] = 0.0
                    else:
                        taken = whole and env._take(actions, i * n_axes)
                        done = env._advance(None if taken else actions[i], 2, taken, previous)
                        rewards[i] = env._observe(obs, i * n_obs)
                        steps[i] += 1
                        if limit is not None and steps[i] >= limit:
                            done = True
                        truncated[i] = ended[i] = done  # the task never terminates
                    flat += env._info_values
                    ticks.append(env._loop.trace.rows - 1)
                    clipped.append(env._clipped)
                    refused.append(env._refused)
            finally:
                mujoco.set_mju_user_warning(previous)
        self._obs = obs
        return (obs, rewards.copy(), np.zeros(n, dtype=bool), np.array(truncated, dtype=bool),
                self._step_infos(flat, ticks, clipped, refused))

    def _step_infos(self, flat: list[float], ticks: list[int], clipped: list[bool],
                    refused: list[str]) -> dict:
        """The worlds' infos (``AlignEnv._info``'s keys, in its order) as Gymnasium's vector
        infos, from what each world read of its trace row (``flat``: the info columns of
        every world's row, world after world) and its control step, clip and refusal: the
        arrays and masks Gymnasium's ``_add_info`` makes of the worlds' own infos world by
        world (a key's values in an array of its first value's type; tests/test_env.py
        compares them). The reads go to numpy as one flat list (no nested shape to discover),
        the columns are taken by index (iterating an array ends in a formatted IndexError)
        and the flags compared in one operation."""
        n = self.num_envs
        a, b = self._info_span
        columns = np.array(flat, dtype=np.float64).reshape(n, b - a).T.copy()
        flags = columns[_FLAG_ROWS] > 0.5  # in view, link up, saturated
        values = [columns[T_S], np.array(ticks, dtype=int), columns[POINTING_LOSS],
                  columns[RECEIVED_POWER], flags[0], flags[1],
                  _LINK_STATE_NAMES.take(columns[LINK_STATE].astype(np.intp)), flags[2],
                  np.array(clipped, dtype=bool), _objects(refused)]
        if self._privileged:
            values.append(_masked(self._truth_keys, [columns[TRUTH_START + i]
                                                     for i in range(len(_TRUTH_NAMES))], n))
        return _masked(self._masked_keys, values, n)

    def close_extras(self, **kwargs) -> None:
        for env in self.envs:
            env.close()


#: The step infos' keys but ``truth``, in ``AlignEnv._info``'s order.
_INFO_KEYS = ("t_s", "control_step", "pointing_loss_db", "received_power_w", "in_view",
              "data_link_up", "link_state", "saturated", "action_clipped", "action_refused")


#: The info columns' rows that hold flags (in view, link up, saturated: ``env.py``'s
#: ``INFO_COLUMNS`` by name), and the link states' names by code, as objects (as
#: ``_add_info`` keeps strings).
_FLAG_ROWS = [IN_VIEW, LINK_UP, SATURATED]
_LINK_STATE_NAMES = np.empty(max(LINK_STATES) + 1, dtype=object)
_LINK_STATE_NAMES[:] = [LINK_STATES.get(code) for code in range(max(LINK_STATES) + 1)]


def _objects(values: list) -> np.ndarray:
    """``values`` in an array of objects (as ``_add_info`` keeps strings)."""
    array = np.empty(len(values), dtype=object)
    array[:] = values
    return array


def _masked(keys: tuple[str, ...], values: list, n: int) -> dict:
    """The infos of ``values`` under ``keys`` (:func:`_with_masks`'s: each key, then its mask
    ``_key``), every one of the n worlds having each: the masks are the rows of one array made
    for the lot, each its own row."""
    items = [None] * (2 * len(values))
    items[0::2] = values
    items[1::2] = np.ones((len(values), n), dtype=np.bool_)  # its rows
    return dict(zip(keys, items, strict=True))


def _with_masks(keys: tuple[str, ...]) -> tuple[str, ...]:
    """``keys`` each followed by the name of its mask (``_key``), in Gymnasium's order."""
    return tuple(name for key in keys for name in (key, f"_{key}"))
