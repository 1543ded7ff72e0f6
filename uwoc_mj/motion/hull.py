"""What MuJoCo itself applies to a free hull on every physics step: the attitude hold and the
water's surface. Both are actuators of the model (no Python runs for them), added by MjSpec.

**Attitude hold** (the drift kinds that hold the start attitude, on a hull whose vehicle holds
it this way): three position actuators with a site transmission and a reference site,

    tau_i = -k_theta e_i - c_theta omega_i,   i = roll, pitch, yaw,

with e the rotation vector from the start attitude (the reference site, fixed in the world) to
the hull's (its site at the hull's origin), about the start attitude's axes, and omega the
hull's angular velocity about them. MuJoCo evaluates it every physics step; its
``implicitfast`` integrator takes the damping implicitly (the actuator's velocity derivative is
in its implicit step), so with step h and the smallest principal moment of inertia I one
axis's step is

    v' = v + h (-k q - c v) / (I + h c),   q' = q + h v',

whose eigenvalues lie inside the unit circle (Jury's test) for every c >= 0 when
h^2 k < 4 I (and on it, undamped, at c = 0): :func:`hold_margin`. A hold applied as a torque
held over the control period T is a sampled loop whose damping alone has the eigenvalue
1 - c T / I (stable only for c T / I < 2); this one has no such limit.

**The surface** (every free hull): buoyancy acts only on what is under the water. A hull that
rises until its top (its vertical half-extent ``h_up`` above its centre, at the start
attitude) breaks the surface at ``surface_z_m`` loses its buoyancy in proportion to how much of
its height ``H`` is out, as UUV Simulator's BuoyantObject (Manhaes et al., OCEANS 2016)
scales a submerged vehicle's buoyancy by the submerged part of its bounding box's height:

    F_z = -B clip((z + h_up - surface_z_m) / H, 0, 1),

B its buoyancy (for a neutral hull its weight), applied at its centre of mass: a general
actuator on a site with a world-fixed reference site at the surface (force = -(B / H) times
the height above it, clamped to [-B, 0] by its force range). A neutral hull that a current or
a wave carries up therefore floats with its top at the surface; it cannot climb out. The
seabed (z = 0) is the scene's plane, which the hulls' collision geoms touch (a contact).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import mujoco
import numpy as np

from uwoc_mj.errors import LeftTheWater

HOLD_AXES = ("roll", "pitch", "yaw")
#: Sites of the hold and the surface: invisible (group 5), tiny.
_SITE = {"group": 5, "size": [0.002, 0.002, 0.002]}


def hold_names(body: str) -> tuple[str, str, tuple[str, ...]]:
    """The hold's site on the hull, its reference site and its actuators (roll, pitch, yaw)."""
    return (f"{body}_attitude", f"{body}_attitude_ref",
            tuple(f"{body}_hold_{axis}" for axis in HOLD_AXES))


def add_attitude_hold(spec: mujoco.MjSpec, body: str, stiffness_n_m_rad: float,
                      damping_n_m_s_rad: float) -> None:
    """The hold's sites and actuators on hull ``body``; :func:`set_attitude_reference` sets the
    attitude it holds once the start pose is known."""
    site, ref, actuators = hold_names(body)
    spec.body(body).add_site(name=site, **_SITE)
    spec.worldbody.add_site(name=ref, **_SITE)
    for i, name in enumerate(actuators):
        gear = [0.0] * 6
        gear[3 + i] = 1.0
        spec.add_actuator(
            name=name, trntype=mujoco.mjtTrn.mjTRN_SITE, target=site, refsite=ref, gear=gear,
            gaintype=mujoco.mjtGain.mjGAIN_FIXED, gainprm=[stiffness_n_m_rad] + [0.0] * 9,
            biastype=mujoco.mjtBias.mjBIAS_AFFINE,
            biasprm=[0.0, -stiffness_n_m_rad, -damping_n_m_s_rad] + [0.0] * 7,
            ctrllimited=mujoco.mjtLimited.mjLIMITED_FALSE)


def set_attitude_reference(model: mujoco.MjModel, body: str, quat: np.ndarray) -> None:
    """Hold hull ``body`` at world attitude ``quat`` (w, x, y, z)."""
    ref = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, hold_names(body)[1])
    if ref >= 0:
        model.site_quat[ref] = quat
        model.site_sameframe[ref] = 0  # the compiler's shortcut would ignore site_quat


def smallest_inertia_kg_m2(model: mujoco.MjModel, body: str) -> float:
    """The smallest principal moment of inertia of ``body`` and everything it carries, about
    its centre of mass (what a torque on the free hull turns)."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)  # at qpos0: the tensor's eigenvalues do not depend on pose
    root = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)
    com = data.subtree_com[root]
    total = np.zeros((3, 3))
    for b in range(model.nbody):
        parent = b
        while parent > root:
            parent = int(model.body_parentid[parent])
        if parent != root or model.body_mass[b] <= 0.0:
            continue
        rot = data.ximat[b].reshape(3, 3)
        offset = data.xipos[b] - com
        total += (rot @ np.diag(model.body_inertia[b]) @ rot.T + model.body_mass[b]
                  * (offset @ offset * np.eye(3) - np.outer(offset, offset)))
    return float(np.linalg.eigvalsh(total)[0])


def hold_margin(stiffness_n_m_rad: float, timestep_s: float, inertia_kg_m2: float) -> float:
    """h^2 k / (4 I): the hold is stable below 1 (module docstring), whatever its damping."""
    return timestep_s * timestep_s * stiffness_n_m_rad / (4.0 * inertia_kg_m2)


def step_eigenvalues(stiffness_n_m_rad: float, damping_n_m_s_rad: float, timestep_s: float,
                     inertia_kg_m2: float) -> np.ndarray:
    """The eigenvalues of one axis's physics step under the hold (module docstring)."""
    h, i = timestep_s, inertia_kg_m2
    a = h * h * stiffness_n_m_rad / (i + h * damping_n_m_s_rad)
    b = h * damping_n_m_s_rad / (i + h * damping_n_m_s_rad)
    return np.linalg.eigvals(np.array([[1.0 - a, (1.0 - b) * h], [-a / h, 1.0 - b]]))


def surface_names(body: str) -> tuple[str, str, str]:
    """The surface's site on the hull, its reference site and its actuator."""
    return f"{body}_buoyancy", f"{body}_surface", f"{body}_surface"


def add_surface(spec: mujoco.MjSpec, body: str) -> None:
    """The surface's sites and actuator for hull ``body``; :func:`set_surface` sizes them."""
    site, ref, actuator = surface_names(body)
    spec.body(body).add_site(name=site, **_SITE)
    spec.worldbody.add_site(name=ref, **_SITE)
    spec.add_actuator(
        name=actuator, trntype=mujoco.mjtTrn.mjTRN_SITE, target=site, refsite=ref,
        gear=[0.0, 0.0, 1.0, 0.0, 0.0, 0.0], gaintype=mujoco.mjtGain.mjGAIN_FIXED,
        gainprm=[0.0] * 10, biastype=mujoco.mjtBias.mjBIAS_AFFINE, biasprm=[0.0] * 10,
        ctrllimited=mujoco.mjtLimited.mjLIMITED_FALSE,
        forcelimited=mujoco.mjtLimited.mjLIMITED_TRUE, forcerange=[-1.0, 0.0])


def hull_extent_m(model: mujoco.MjModel, data: mujoco.MjData, body: str) -> tuple[float, float]:
    """How far the hull's geoms (all but decoration, group 2) reach above and below its
    centre of mass in ``data``'s pose (m): (h_up, h_down)."""
    root = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)
    com_z = float(data.subtree_com[root][2])
    top, bottom = -math.inf, math.inf
    for g in range(model.ngeom):
        b = int(model.geom_bodyid[g])
        while b > root:
            b = int(model.body_parentid[b])
        if b != root or model.geom_group[g] == 2:
            continue
        centre, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
        rot = data.geom_xmat[g].reshape(3, 3)
        reach = float(np.abs(rot[2]) @ half)  # the box's vertical half-extent in the world
        z = float(data.geom_xpos[g][2] + rot[2] @ centre)
        top, bottom = max(top, z + reach), min(bottom, z - reach)
    if not math.isfinite(top):
        return 0.0, 0.0
    return top - com_z, com_z - bottom


def set_surface(model: mujoco.MjModel, data: mujoco.MjData, body: str, surface_z_m: float,
                buoyancy_n: float) -> tuple[float, float]:
    """Size hull ``body``'s surface from its start pose in ``data`` (after ``mj_forward``): its
    site at its centre of mass, the reference where the centre is when its top touches the
    surface, the force B / H per metre above it, at most B. Returns (h_up, h_down)."""
    site_name, ref_name, act_name = surface_names(body)
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site_name)
    if site < 0:
        return 0.0, 0.0
    root = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)
    ref = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, ref_name)
    act = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, act_name)
    rot = data.xmat[root].reshape(3, 3)
    model.site_pos[site] = rot.T @ (data.subtree_com[root] - data.xpos[root])
    model.site_sameframe[site] = model.site_sameframe[ref] = 0  # else site_pos is ignored
    up, down = hull_extent_m(model, data, body)
    height = max(up + down, 1e-3)
    model.site_pos[ref] = (0.0, 0.0, surface_z_m - up)
    model.actuator_biasprm[act, :3] = (0.0, -buoyancy_n / height, 0.0)
    model.actuator_forcerange[act] = (-buoyancy_n, 0.0)
    return up, down


def copy_to_spec(model: mujoco.MjModel, spec: mujoco.MjSpec, body: str) -> None:
    """Write what :func:`set_attitude_reference` and :func:`set_surface` set in the compiled
    model back into ``spec``, so that a model compiled from it again holds the same."""
    site_name, ref_name, _ = hold_names(body)
    buoyancy, surface, actuator = surface_names(body)
    for name in (site_name, ref_name, buoyancy, surface):
        site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)
        if site >= 0:
            spec.site(name).pos = model.site_pos[site].copy()
            spec.site(name).quat = model.site_quat[site].copy()
    act = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, actuator)
    if act >= 0:
        spec.actuator(actuator).biasprm = model.actuator_biasprm[act].copy()
        spec.actuator(actuator).forcerange = model.actuator_forcerange[act].copy()


class _Hull:
    """One free hull as :class:`Waterline` sees it."""

    __slots__ = ("root", "who", "down", "height", "geoms", "fluid", "fraction")

    def __init__(self, model: mujoco.MjModel, fluid: np.ndarray, body: str, who: str,
                 up: float, down: float, scaled: bool) -> None:
        self.root = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)
        self.who, self.down, self.height = who, down, max(up + down, 1e-3)
        geoms = [g for g in range(model.ngeom) if model.geom_fluid[g, 0] > 0.0
                 and _in_subtree(model, int(model.geom_bodyid[g]), self.root)]
        #: The ellipsoid geoms whose fluid parameters are scaled (None: not scaled), and those
        #: parameters submerged (drag and lift coefficients, added mass and inertia).
        self.geoms = geoms if scaled and geoms else None
        self.fluid = fluid[geoms, 1:].copy() if self.geoms else None
        self.fraction = 1.0


class Waterline:
    """Each control period, how much of each free hull is under the water, and what follows:
    MuJoCo's fluid forces on the hull (its ellipsoid geoms' drag, lift and added mass) scaled
    by the submerged fraction s = clip((surface - bottom) / H, 0, 1), held over the period,
    so that a hull out of the water feels no water (a hull thrown out falls back). A hull whose
    vehicle brings its own hydrodynamics (fossen.c, which knows no surface) stops the run
    when it is entirely out of the water, and any hull whose centre is below the seabed
    stops it (:class:`~uwoc_mj.errors.LeftTheWater`). The buoyancy is :func:`set_surface`'s
    actuator's, every physics step."""

    def __init__(self, model: mujoco.MjModel, fluid: np.ndarray, surface_z_m: float,
                 hulls: list[tuple[str, str, float, float, bool]]) -> None:
        """``fluid``: the model's ``geom_fluid`` as compiled (a run may leave it scaled);
        ``hulls``: (body, who, h_up, h_down, scale MuJoCo's fluid forces) for each."""
        self.model, self.surface = model, surface_z_m
        self._hulls = [_Hull(model, fluid, *hull) for hull in hulls]
        self._rows_of: mujoco.MjData | None = None
        self._rows: list[np.ndarray] = []
        #: The steady period in one call, ``steady(surface, *self._steady_args)`` (True:
        #: every hull's fraction as it holds it, none leaving the water: nothing to do), given
        #: by the loop where it is compiled (sim/tick_native.py, which then clears _rows_of so
        #: that the next tick binds its arguments), and ``hold`` its rows' buffers held once;
        #: None: the tick as written.
        self.steady: Callable[..., bool] | None = None
        self.hold: Callable | None = None
        self._steady_args: tuple = ()

    def reset(self) -> None:
        """Every hull submerged: the fluid parameters as compiled."""
        for hull in self._hulls:
            hull.fraction = math.nan  # whatever an earlier run left, write them
            self._scale(hull, 1.0)

    def _scale(self, hull: _Hull, fraction: float) -> None:
        if fraction != hull.fraction and hull.geoms is not None:
            self.model.geom_fluid[hull.geoms, 1:] = hull.fluid * fraction
        hull.fraction = fraction

    def tick(self, data: mujoco.MjData, t: float) -> None:
        """The fractions at this tick (``data``'s kinematics current), or stop the run."""
        if data is self._rows_of and self.steady is not None and self.steady(
                self.surface, *self._steady_args):
            return
        surface = self.surface
        if data is not self._rows_of:  # each hull's subtree_com row, a view resolved once
            self._rows = [data.subtree_com[hull.root] for hull in self._hulls]
            self._rows_of = data
            hulls = tuple(self._hulls)  # and steady's arguments, the rows' buffers held
            self._steady_args = () if self.steady is None else (
                tuple(self.hold(row, False) for row in self._rows), hulls,
                tuple(hull.down for hull in hulls), tuple(hull.height for hull in hulls),
                tuple(hull.geoms is None for hull in hulls))
        for hull, row in zip(self._hulls, self._rows, strict=True):
            z = row.item(2)  # a float: the same arithmetic as on numpy's scalar
            bottom = z - hull.down
            fraction = (surface - bottom) / hull.height  # clipped to [0, 1] as min and max do
            fraction = fraction if fraction > 0.0 else 0.0
            fraction = fraction if fraction < 1.0 else 1.0
            if fraction != hull.fraction:
                self._scale(hull, fraction)
            if fraction <= 0.0 and hull.geoms is None:
                raise LeftTheWater(t, f"the {hull.who} left the water: its bottom is at z = "
                                   f"{bottom:.3f} m, above the surface (water.surface_z_m = "
                                   f"{surface:g} m), and its vehicle's own hydrodynamics "
                                   "(Fossen's model) hold only under water")
            if z < 0.0:
                raise LeftTheWater(t, f"the {hull.who} went through the seabed: its centre is "
                                   f"at z = {z:.3f} m, below z = 0")


def _in_subtree(model: mujoco.MjModel, body: int, root: int) -> bool:
    while body > root:
        body = int(model.body_parentid[body])
    return body == root
