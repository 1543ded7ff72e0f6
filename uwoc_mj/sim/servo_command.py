"""The servo-aware command stage: the Goal Velocities that make the servo do what eq. 6 says.

The trackers' model (eq. 6) has the gimbal turn at the rate r_k they ask for over the whole
period [k, k+1]: it moves by r_k T and has the rate r_k at tick k+1. The XM430's own velocity
PI loop (``sim/gimbal.py``) does not: given r_k as its Goal Velocity it reaches 41 % of a step
after one 0.1 s control period. This stage stands between the rate ``sim/gimbal.send`` writes
for the coming period (eq. 6's, ``sim/end.eq6_rates``, after the backlash: the output
shaft's) and the Goal Velocities the servo gets: an inverse of the servo's model, as servo
practice pre-compensates a known loop, from what the controller of a real XM430 has:

- the servo's model, all data-sheet values: the loop's gains k_P, k_I (the e-Manual's, as the
  actuators carry them, ``sim/gimbal.velocity_loop_gains``), the motor's back-EMF and the
  gear's friction (the joint's damping), the rotor's reflected inertia (armature) plus the
  links' own about the joint (MuJoCo's mass matrix at the start pose), MuJoCo's timestep;
- what the servo reports: its encoder angle (Present Position, whole counts) and its rate
  (Present Velocity, whole velocity units), never the true bearing of anything;
- the firmware's integral state, which it does not report but which follows from the commands
  sent: the integral of the velocity error since the start, the lag e of the loop's reference
  angle (the integral of the Goal Velocities) behind the joint's angle.

**The model.** Per axis, with J the joint's inertia and b its damping, the torque is
k_P (c - v) + k_I e - b v and e' = c - v. Stepped as MuJoCo steps it (``implicitfast``: the
damping and the P term's rate derivative implicit, a = torque / (J + h (b + k_P)), then v, q
and the reference by semi-implicit Euler), the period's steps with the Goal Velocity c_1 over
the first half and c_2 over the second are one linear map on x = [dq, v, e] (dq: the joint's
displacement since the tick):

    x_(k+1) = Phi x_k + Gamma [c_1, c_2]

**The inverse.** Two Goal Velocities a period (at the tick and half a period later, as a host
writes a servo's goal at twice its control rate) meet the two things eq. 6 says of the period:
the joint turns by r_k T and has the rate r_k at tick k+1. (One a period can meet only one of
them: the displacement alone is unstable, the sampled servo's zero at -1.19 making the commands
alternate and grow; the rate alone moves the joint by about (r_(k-1) + r_k) T / 2, which halves
the effect of each u and takes the narrow-beam trackers' LQR loop to a pole of 0.98.) The lag
at the period's end is left free; its map from one period to the next has the eigenvalue 0.04
(the default servo), so nothing builds up. Each Goal Velocity is sent in the servo's whole
velocity units, as the firmware takes them, within the rate limit: c_1 is the unrounded
inverse's rounded down or up, whichever lets c_2 (by least squares on the two targets, the
displacement counted as a rate over the period, then rounded) miss them least.

**The state.** The rate is the model's prediction kept within half a unit of what the servo
reports; the lag is the model's, from 0 at the start. The joint's angle is known as an
interval: within half a count of each encoder reading, moved by the model's displacement
between readings; an encoder reading outside the moved interval means the joint turned other
than the model said (the base's motion, water drag on the links, the torque's clamp at the
stall torque, none of them in the model): the interval and the lag are shifted by the
difference. So the encoder's counts neither bias the lag nor leave it adrift. Exact readings
(``encoder_counts_per_rev = 0``, ``velocity_unit_rad_s = 0``) are the state itself.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from uwoc_mj.sim import tick_native
from uwoc_mj.sim.gimbal import Servo

_DEG_PER_RAD = 180.0 / math.pi
#: AxisModel.of's axes by their numbers' bits (struct-packed: -0.0 and 0.0 apart), at most
#: _MADE_LIMIT of them (a training run's resets each meet a new pan inertia).
_MADE: dict[bytes, AxisModel] = {}
_MADE_LIMIT = 64
_PACK = struct.Struct("<5dq").pack


def _step_map(inertia_kg_m2: float, damping_n_m_s: float, kp_n_m_s: float, ki_n_m: float,
              timestep_s: float) -> tuple[np.ndarray, np.ndarray]:
    """One physics step on x = [dq, v, e] with the Goal Velocity c: x+ = S x + s c."""
    h = float(timestep_s)
    b, kp, ki = float(damping_n_m_s), float(kp_n_m_s), float(ki_n_m)
    implicit = float(inertia_kg_m2) + h * (b + kp)
    a_row = np.array([0.0, -(b + kp), ki]) / implicit  # the acceleration per state
    a_c = kp / implicit
    step = np.eye(3)
    step[1] += h * a_row  # v+ = v + h a
    step[0] += h * step[1]  # dq+ = dq + h v+
    step[2] -= h * step[1]  # e+ = e + h (c - v+)
    return step, np.array([h * h * a_c, h * a_c, h - h * h * a_c])


@dataclass(frozen=True)
class AxisModel:
    """One axis's servo (module docstring): ``steps`` physics steps of ``timestep_s`` make a
    control period, the second Goal Velocity is sent after ``switch_step`` of them. ``phi``
    and ``gamma`` map [dq rad, v rad/s, e rad] at the tick and the two Goal Velocities (rad/s)
    to the state at the next tick."""

    inertia_kg_m2: float
    damping_n_m_s: float
    kp_n_m_s: float
    ki_n_m: float
    timestep_s: float
    steps: int
    switch_step: int
    phi: np.ndarray  # (3, 3)
    gamma: np.ndarray  # (3, 2): columns c_1, c_2

    @classmethod
    def of(cls, inertia_kg_m2: float, damping_n_m_s: float, kp_n_m_s: float, ki_n_m: float,
           timestep_s: float, steps: int) -> AxisModel:
        """The axis of these numbers; one made for the same numbers bit for bit before (a
        reset whose start pose leaves this joint's inertia as it was: the tilt axis's, the
        pan axis's own at an unchanged tilt) is copied instead of stepped again."""
        key = _PACK(float(inertia_kg_m2), float(damping_n_m_s), float(kp_n_m_s),
                    float(ki_n_m), float(timestep_s), int(steps))
        made = _MADE.get(key)
        if made is None:
            made = cls._stepped(inertia_kg_m2, damping_n_m_s, kp_n_m_s, ki_n_m, timestep_s,
                                steps)
            if len(_MADE) >= _MADE_LIMIT:
                _MADE.clear()
            _MADE[key] = made
        return cls(made.inertia_kg_m2, made.damping_n_m_s, made.kp_n_m_s, made.ki_n_m,
                   made.timestep_s, made.steps, made.switch_step, made.phi.copy(),
                   made.gamma.copy())

    @classmethod
    def _stepped(cls, inertia_kg_m2: float, damping_n_m_s: float, kp_n_m_s: float,
                 ki_n_m: float, timestep_s: float, steps: int) -> AxisModel:
        """The axis stepped period by period (:meth:`of`'s numbers)."""
        step, step_c = _step_map(inertia_kg_m2, damping_n_m_s, kp_n_m_s, ki_n_m, timestep_s)
        steps = int(steps)
        switch = steps // 2
        # [Phi | Gamma] as one (3, 5) product a step: each column is the product it would be
        # alone (the same numbers bit for bit as Phi and Gamma stepped apart), in half the
        # matrix products, written into two arrays in turn; each array's two Gamma columns
        # are views made once.
        both, spare = np.zeros((3, 5)), np.empty((3, 5))
        both[:, :3] = np.eye(3)
        now, other = (both, both[:, 3], both[:, 4]), (spare, spare[:, 3], spare[:, 4])
        matmul = np.matmul
        for i in range(steps):
            matmul(step, now[0], out=other[0])
            now, other = other, now
            column = now[1] if i < switch else now[2]
            column += step_c
        both = now[0]
        return cls(float(inertia_kg_m2), float(damping_n_m_s), float(kp_n_m_s), float(ki_n_m),
                   float(timestep_s), steps, switch, both[:, :3].copy(), both[:, 3:].copy())

    @classmethod
    def from_model(cls, model: mujoco.MjModel, start_qpos: np.ndarray,
                   axis: tuple[int, int, int], steps: int,
                   scratch: mujoco.MjData | None = None) -> AxisModel:
        """From the compiled model: ``axis`` = (velocity actuator, intvelocity actuator, joint)
        ids; the joint's inertia is the mass matrix's diagonal (armature included) at
        ``start_qpos``, computed in ``scratch`` (an MjData of ``model``, reset first: its
        state is lost) or in a new MjData without it."""
        return cls.from_models(model, start_qpos, [axis], steps, scratch)[0]

    @classmethod
    def from_models(cls, model: mujoco.MjModel, start_qpos: np.ndarray,
                    axes: Sequence[tuple[int, int, int]], steps: int,
                    scratch: mujoco.MjData | None = None) -> list[AxisModel]:
        """:meth:`from_model` of each of ``axes``, their inertias read from one forward pass
        at ``start_qpos``."""
        if scratch is None:
            data = mujoco.MjData(model)
        else:  # as a new one is, without its allocation
            data = scratch
            mujoco.mj_resetData(model, data)
        data.qpos[:] = start_qpos
        mujoco.mj_forward(model, data)
        unit, column = np.zeros(model.nv), np.zeros(model.nv)
        made = []
        for vel, integral, joint in axes:
            dof = int(model.jnt_dofadr[joint])
            unit[:] = 0.0
            unit[dof] = 1.0
            mujoco.mj_mulM(model, data, column, unit)  # the mass matrix's column of the joint
            made.append(cls.of(float(column[dof]), float(model.dof_damping[dof]),
                               float(model.actuator_gainprm[vel, 0]),
                               float(model.actuator_gainprm[integral, 0]),
                               float(model.opt.timestep), steps))
        return made

    @property
    def period_s(self) -> float:
        return self.steps * self.timestep_s

    def predict(self, rate_rad_s: float, lag_rad: float, goals_rad_s: Sequence[float]
                ) -> tuple[float, float, float]:
        """(displacement rad, rate rad/s, lag rad) at the next tick from the rate and lag at
        this one and the period's two Goal Velocities."""
        x = self.phi @ np.array([0.0, rate_rad_s, lag_rad]) + self.gamma @ np.asarray(
            goals_rad_s, dtype=float)
        return float(x[0]), float(x[1]), float(x[2])

    def inverse(self) -> tuple[np.ndarray, np.ndarray]:
        """(W, F): the Goal Velocities that meet eq. 6's period, [c_1, c_2] = W @ [r T, r] -
        F @ [v, e], unrounded."""
        w = np.linalg.inv(self.gamma[:2])
        return w, w @ self.phi[:2, 1:]


class ServoCommand:
    """Both axes' command stage (module docstring) for one gimbal: :meth:`begin` at the start
    of each run, :meth:`plan` at each tick (it returns the first Goal Velocities),
    :attr:`second` the ones to send after :attr:`switch_step` physics steps."""

    def __init__(self, axes: Sequence[AxisModel], servo: Servo, rate_limit_rad_s: float,
                 kernel: str | None = None) -> None:
        """``kernel``: "c" (``servo_command.c``, the same numbers bit for bit), "python"
        (this module's reference), or None for the compiled one when it is built."""
        self.axes = tuple(axes)
        self.servo = servo
        self.period_s = self.axes[0].period_s
        self.switch_step = self.axes[0].switch_step
        self.rate_limit_rad_s = (servo.rate_limit_rad_s if servo.quantised
                                 else float(rate_limit_rad_s))
        #: A period of one physics step has no second half: the rate is sent as it is.
        self.passthrough = self.switch_step < 1
        # The hot path's coefficients as floats, per axis (module docstring): c_1 = w r -
        # f_v v - f_e e; then c_2 by least squares on both targets given c_1 (the
        # displacement counted as a rate over the period), and the next tick's state.
        self._coef = []
        for a in self.axes if not self.passthrough else ():
            w, f = a.inverse()
            t = a.period_s
            phi, gam = a.phi, a.gamma
            g2 = (gam[0, 1] / t, gam[1, 1])
            norm = g2[0] * g2[0] + g2[1] * g2[1]
            self._coef.append(tuple(float(x) for x in (
                w[0, 0] * t + w[0, 1], f[0, 0], f[0, 1],  # 0-2: c_1
                phi[0, 1] / t, phi[0, 2] / t, gam[0, 0] / t, g2[0],  # 3-6: dq / T
                phi[1, 1], phi[1, 2], gam[1, 0], g2[1],  # 7-10: v at the next tick
                phi[2, 1], phi[2, 2], gam[2, 0], gam[2, 1],  # 11-14: e at the next tick
                g2[0] / norm, g2[1] / norm)))  # 15-16: c_2's least squares
        self._half_count = 0.5 * servo.count_rad
        self._half_unit = 0.5 * servo.unit_rad_s
        # The servo's numbers the hot path reads, bound once.
        self._quantised = servo.quantised
        self._unit_rad_s = servo.unit_rad_s
        self._max_units = servo.max_units
        self._units = servo.units
        self._reported_rate = servo.reported_rate
        # The compiled stage (sim/tick_native.py): its numbers, coefficients and state (per
        # axis: the angle's interval lo, hi, the lag, the model's rate) in one array.
        native = None if kernel == "python" else tick_native.module()
        if kernel == "c" and native is None:  # not built, or stale (tick_native.missing)
            raise RuntimeError(f"the servo command stage's compiled arithmetic: "
                               f"{tick_native.missing()}")
        if kernel not in (None, "c", "python"):
            raise ValueError(f"kernel: expected 'c', 'python' or None, got {kernel!r}")
        self._native = native if not self.passthrough and len(self.axes) == 2 else None
        if self._native is not None:
            numbers = (self._half_count, self._half_unit, float(self._quantised),
                       self._unit_rad_s, float(self._max_units), self.period_s,
                       servo.unit_deg, self.rate_limit_rad_s)
            assert len(numbers) == tick_native.N_PARAMS
            self._block = np.array(numbers + tuple(x for k in self._coef for x in k)
                                   + (0.0,) * (4 * len(self.axes)))
            self._state = self._block[len(numbers) + 17 * len(self.axes):].reshape(-1, 4)
        self.begin([math.nan] * len(self.axes))

    @classmethod
    def for_gimbal(cls, model: mujoco.MjModel, start_qpos: np.ndarray, velocity_loop,
                   servo: Servo, steps_per_period: int, rate_limit_rad_s: float,
                   scratch: mujoco.MjData | None = None) -> ServoCommand:
        """The stage of one gimbal: ``velocity_loop`` holds (velocity actuator, intvelocity
        actuator, joint) ids for pan and tilt (``Ids.velocity_loop``); ``scratch`` an MjData
        of ``model`` to compute the inertias in (``World.scratch_data``: making one costs more
        than all the rest of the stage; :meth:`AxisModel.from_model`)."""
        if scratch is None:
            scratch = mujoco.MjData(model)
        axes = AxisModel.from_models(model, start_qpos, velocity_loop, steps_per_period,
                                     scratch)
        return cls(axes, servo, rate_limit_rad_s)

    def begin(self, encoder_rad: Sequence[float]) -> None:
        """At rest with nothing integrated (the firmware's lag 0), each joint's angle within
        half a count of the encoder's reading ``encoder_rad``."""
        n, hc = len(self.axes), self._half_count
        #: Per axis, the interval (rad) the joint's angle lies in by the encoder's readings and
        #: the model's displacements since (module docstring, "The state").
        self.angle_bounds = [(float(q) - hc, float(q) + hc) for q in encoder_rad[:n]]
        #: Per axis, the firmware's lag e (rad) and the model's rate at the coming tick.
        self.lag_rad = [0.0] * n
        self.rate_rad_s = [math.nan] * n
        self.first = [0.0] * n
        self.second = [0.0] * n
        if self._native is not None:
            self._store()

    def _store(self) -> None:
        """The Python reference's state into the compiled stage's array."""
        for a, row in enumerate(self._state):
            row[:] = (*self.angle_bounds[a], self.lag_rad[a], self.rate_rad_s[a])

    def _load(self) -> None:
        """The compiled stage's state into the Python reference's lists."""
        rows = self._state.tolist()
        self.angle_bounds = [(lo, hi) for lo, hi, _, _ in rows]
        self.lag_rad = [lag for _, _, lag, _ in rows]
        self.rate_rad_s = [rate for _, _, _, rate in rows]

    def state(self) -> tuple[list, list, list]:
        """(angle intervals, lags, model rates) per axis, whichever kernel keeps them."""
        if self._native is not None:
            self._load()
        return list(self.angle_bounds), list(self.lag_rad), list(self.rate_rad_s)

    def observe(self, axis: int, encoder_rad: float, joint_rad_s: float) -> tuple[float, float]:
        """This tick's (angle rad, rate rad/s) of one joint from its readings (the encoder's
        angle, the joint's rate as the servo reports it, ``Servo.reported_rate``), and the
        lag corrected where the readings contradict the model (module docstring)."""
        hc, hu = self._half_count, self._half_unit
        lo, hi = self.angle_bounds[axis]
        m_lo, m_hi = encoder_rad - hc, encoder_rad + hc
        if hi < m_lo or lo > m_hi:  # the joint moved other than the model said: by shift
            shift = m_lo - hi if hi < m_lo else m_hi - lo
            self.lag_rad[axis] -= shift
            lo, hi = lo + shift, hi + shift
        lo, hi = max(lo, m_lo), min(hi, m_hi)
        self.angle_bounds[axis] = (lo, hi)
        reported = self._reported_rate(joint_rad_s)
        v = self.rate_rad_s[axis]
        v = reported if v != v else min(max(v, reported - hu), reported + hu)
        return 0.5 * (lo + hi), v

    def _goal(self, c: float) -> float:
        """``c`` as the servo takes it: whole velocity units within the rate limit."""
        if self._quantised:
            return self._units(c * self.period_s * _DEG_PER_RAD) * self._unit_rad_s
        limit = self.rate_limit_rad_s
        return c if abs(c) <= limit else math.copysign(limit, c)

    def _pair(self, k: tuple, r: float, v: float, e: float
              ) -> tuple[float, float, float, float]:
        """(c_1, c_2) as sent for the target rate ``r`` from the rate ``v`` and lag ``e``,
        and what the state and c_1 leave of the two targets (rad/s). c_1 is the unrounded
        inverse's rounded down or up, whichever leaves the smaller least-squares residual
        with c_2 by least squares on both targets and rounded."""
        w_r, f_v, f_e, dq_v, dq_e, dq_1, dq_2, v_v, v_e, v_1, v_2 = k[:11]
        ls_dq, ls_v = k[15], k[16]
        exact = w_r * r - f_v * v - f_e * e
        goal = self._goal
        # What the state alone moves and leaves at the next tick, common to both options
        # (the sums below add c_1's share to these, in the same order as written out).
        dq_state, v_state = dq_v * v + dq_e * e, v_v * v + v_e * e
        if not self._quantised:
            c1 = goal(exact)
            dq_left = r - (dq_state + dq_1 * c1)
            v_left = r - (v_state + v_1 * c1)
            return c1, goal(ls_dq * dq_left + ls_v * v_left), dq_left, v_left
        # Rounded down, then up: already whole units, so the servo takes them as they are
        # within its limit (units() of a whole number of units is that number).
        unit, most = self._unit_rad_s, self._max_units
        c1 = float(min(max(math.floor(exact / unit), -most), most)) * unit
        dq_left = r - (dq_state + dq_1 * c1)
        v_left = r - (v_state + v_1 * c1)
        c2 = goal(ls_dq * dq_left + ls_v * v_left)
        up = float(min(max(math.ceil(exact / unit), -most), most)) * unit
        dq_up = r - (dq_state + dq_1 * up)
        v_up = r - (v_state + v_1 * up)
        c2_up = goal(ls_dq * dq_up + ls_v * v_up)
        if ((dq_up - dq_2 * c2_up) ** 2 + (v_up - v_2 * c2_up) ** 2
                < (dq_left - dq_2 * c2) ** 2 + (v_left - v_2 * c2) ** 2):
            return up, c2_up, dq_up, v_up
        return c1, c2, dq_left, v_left

    def plan(self, rate_rad_s: Sequence[float], encoder_rad: Sequence[float],
             joint_rad_s: Sequence[float]) -> list[float]:
        """The period's Goal Velocities per axis (rad/s): those that move each joint by
        ``rate_rad_s`` times the period and bring it to that rate at the next tick, from the
        encoder's angles (rad, as read) and the joints' rates (rad/s, true: the servo reports
        them in whole units, :meth:`observe`). Returns the first half's; :attr:`second` holds
        the second's."""
        if self._native is not None:
            got = self._native.plan(self._block, 2, rate_rad_s[0], rate_rad_s[1],
                                    encoder_rad[0], encoder_rad[1], joint_rad_s[0],
                                    joint_rad_s[1])
            if got is not None:
                self.first, self.second = [got[0], got[2]], [got[1], got[3]]
                return self.first
            # A non-finite value met a rounding: the reference says what it does then.
            self._load()
            try:
                return self._plan(rate_rad_s, encoder_rad, joint_rad_s)
            finally:
                self._store()
        return self._plan(rate_rad_s, encoder_rad, joint_rad_s)

    def _plan(self, rate_rad_s: Sequence[float], encoder_rad: Sequence[float],
              joint_rad_s: Sequence[float]) -> list[float]:
        """The Python reference of :meth:`plan`."""
        first, second = self.first, self.second
        if self.passthrough:
            for a in range(len(self.axes)):
                first[a] = second[a] = self._goal(rate_rad_s[a])
            return first
        period = self.period_s
        bounds, lags, rates = self.angle_bounds, self.lag_rad, self.rate_rad_s
        pair = self._pair
        for a, k in enumerate(self._coef):
            r = rate_rad_s[a]
            _, v = self.observe(a, encoder_rad[a], joint_rad_s[a])
            e = lags[a]
            c1, c2, dq_left, v_left = pair(k, r, v, e)
            first[a], second[a] = c1, c2
            # The model's next tick: the angle's interval moves by the displacement.
            dq = period * (r - dq_left + k[6] * c2)
            lo, hi = bounds[a]
            bounds[a] = (lo + dq, hi + dq)
            rates[a] = r - v_left + k[10] * c2
            lags[a] = k[11] * v + k[12] * e + k[13] * c1 + k[14] * c2
        return first


def send_first(ctrl, stage: ServoCommand, act_rate, encoder_rad: Sequence[float],
               joint_rad_s: Sequence[float]) -> None:
    """At the tick, after ``sim/gimbal.send``: the rate it wrote for each axis (the output
    shaft's rate for the coming period, after the backlash) becomes the first Goal Velocity
    that reaches it (:meth:`ServoCommand.plan`), in both actuators of each axis's loop
    (``act_rate``: pan's and tilt's (velocity, intvelocity) ids)."""
    (pan, pan_i), (tilt, tilt_i) = act_rate
    native = stage._native
    if native is not None:  # ctrl read, planned and written in one call (sim/tick_native.py)
        got = native.first(ctrl, stage._block, pan, pan_i, tilt, tilt_i, encoder_rad[0],
                           encoder_rad[1], joint_rad_s[0], joint_rad_s[1])
        if got is not None:
            stage.first, stage.second = [got[0], got[2]], [got[1], got[3]]
            return
    first = stage.plan((ctrl[pan], ctrl[tilt]), encoder_rad, joint_rad_s)
    ctrl[pan] = ctrl[pan_i] = first[0]
    ctrl[tilt] = ctrl[tilt_i] = first[1]


def send_second(ctrl, stage: ServoCommand, act_rate) -> None:
    """Half a period after the tick: the second Goal Velocities, in both actuators of each
    axis's loop."""
    (pan, pan_i), (tilt, tilt_i) = act_rate
    ctrl[pan] = ctrl[pan_i] = stage.second[0]
    ctrl[tilt] = ctrl[tilt_i] = stage.second[1]
