"""uwoc-mj as a library: run a scenario in memory and get its metrics and trace back.

    import uwoc_mj
    result = uwoc_mj.simulate("default", seed=3, overrides={"water.preset": "clear_ocean"})
    result.metrics["rmse_phi_deg"], result.trace["phi_rad"]
    result.save("runs/mine")          # the ordinary run folder, as `uwoc-mj run` writes it

Nothing is written unless asked. ``Result.metrics`` is the dict of metrics.json, with the same
values as a `uwoc-mj run` of the same resolved scenario, except the timing keys
(``wall_time_s``, ``realtime_factor``). The same scenario and seed give the same trace, bit for
bit. A user's own controller (``command(x_hat) -> u`` and ``reset()``, the interface of
``tracking/control.py``) closes the loop with ``simulate(..., controller_object=obj)``:
docs/api.md has an example that reproduces the built-in LQR.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from uwoc_mj.errors import UserInputError
from uwoc_mj.outputs import rundir
from uwoc_mj.resources import find_scenario, shipped_scenarios
from uwoc_mj.runner import Run
from uwoc_mj.scenario import (
    Scenario,
    UserObjects,
    dumps,
    from_dict,
    load,
    to_dict,
    warn_tilt_stop_crossing,
    with_overrides,
)
from uwoc_mj.sim.loop import FrameLog
from uwoc_mj.sim.trace import COLUMN, TRACE_COLUMNS, Trace
from uwoc_mj.sim.world import World

ScenarioSource = str | Path | Mapping | Scenario


def scenarios() -> dict[str, str]:
    """The shipped scenarios: name -> one-line description."""
    return shipped_scenarios()


def load_scenario(source: ScenarioSource) -> Scenario:
    """A scenario from a shipped name (``"default"``), a path, a dict in the TOML's shape, or a
    :class:`~uwoc_mj.scenario.Scenario` (returned as it is). Validated like a file."""
    if isinstance(source, Scenario):
        return source
    if isinstance(source, Mapping):
        return from_dict(dict(source), "<dict>")
    if isinstance(source, (str, Path)):  # a study file runs its scenario, as uwoc-mj run does
        # (its [sweep] table is uwoc-mj sweep's, which checks it, as run and check do)
        return load(find_scenario(str(source)), study=True)
    raise UserInputError(f"scenario: expected a name, a path, a dict or a Scenario, got "
                         f"{type(source).__name__}")


class Columns(Mapping):
    """A run's trace: columns by name (numpy arrays, one row per control step)."""

    def __init__(self, trace: Trace) -> None:
        self._data = trace.filled.copy()
        self._data.setflags(write=False)
        self._index = COLUMN

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self._index:
            raise KeyError(f"{name!r}: not a trace column (columns: {', '.join(self._index)})")
        return self._data[:, self._index[name]]

    def __iter__(self) -> Iterator[str]:
        return iter(self._index)

    def __len__(self) -> int:
        return len(self._index)

    @property
    def rows(self) -> int:
        return self._data.shape[0]

    def to_pandas(self):
        """The trace as a pandas DataFrame (pandas is optional: the ``pandas`` extra)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("Columns.to_pandas needs pandas: pip install 'uwoc-mj[pandas]' "
                              "(or pip install pandas)") from None
        return pd.DataFrame({name: self[name] for name in self})


@dataclass(frozen=True)
class Result:
    """One simulated run, in memory."""

    scenario: Scenario  # resolved: every default filled in
    metrics: dict
    trace: Columns
    _trace: Trace
    _world: World
    _objects: dict  # the user's controller and estimator objects, if any

    def save(self, out_dir: str | Path) -> Path:
        """Write the ordinary run folder (scenario.toml, trace.csv, metrics.json)."""
        out = rundir.prepare_run_dir(Path(out_dir))
        rundir.write_atomic(out / "scenario.toml", dumps(self.scenario))
        rundir.write_trace_csv(out / "trace.csv", self._trace)
        rundir.write_metrics(out / "metrics.json", self.metrics)
        return out

    def _frames(self, fps: float) -> FrameLog:
        """Re-simulate with frames recorded (the same numbers: sinks never change the run)."""
        frames = FrameLog(fps)
        Run(self.scenario, world=self._world, **self._objects).simulate(frames=frames)
        return frames

    def video(self, path: str | Path, *, fps: float = 30.0, width: int = 1280,
              height: int = 720, camera: str = "overview", shadows: bool = False,
              crf: int = 23) -> Path:
        """Render an H.264 video of the run (as ``uwoc-mj run --video``)."""
        from uwoc_mj.outputs import video

        frames = self._frames(fps)
        times, qpos = frames.arrays()
        columns = {name: self.trace[name] for name in TRACE_COLUMNS}
        video.render_video(self._world.model, times, qpos, columns, Path(path), camera=camera,
                           width=width, height=height, fps=fps, shadows=shadows,
                           mocap_pos=frames.mocap_array(), crf=crf, spheres=frames.spheres,
                           **video.overlay_of(self._world.scenario))
        return Path(path)

    def recording(self, path: str | Path, *, fps: float = 30.0) -> Path:
        """Write a Rerun recording of the run (as ``uwoc-mj run --rerun``)."""
        from uwoc_mj.outputs.recording import write_recording
        from uwoc_mj.outputs.recording_process import scenario_view

        frames = self._frames(fps)
        columns = {name: self.trace[name] for name in TRACE_COLUMNS}
        write_recording(Path(path), self._world.model, scenario_view(self.scenario),
                        *frames.arrays(), columns, frames.mocap_array(), frames.spheres)
        return Path(path)


def simulate(scenario: ScenarioSource = "default", *, seed: int | None = None,
             controller: str | None = None, duration_s: float | None = None,
             overrides: Mapping[str, object] | None = None,
             controller_object=None, estimator_object=None) -> Result:
    """Run ``scenario`` in memory; write nothing.

    ``seed``, ``controller`` (a built-in kind) and ``duration_s`` override the scenario's;
    ``overrides`` sets any dotted key (``{"water.preset": "clear_ocean"}``), validated like a
    file value (None: the key's default). ``controller_object`` replaces the built-in controller
    on every axis with a user's object that has ``command(x_hat) -> u`` and ``reset()``
    (tracking/control.py's interface, the paper's units: x_hat = [x1 V, phi deg, phi change per
    period deg], u in deg per period per period). ``estimator_object`` replaces the estimator
    with a user's tracker: the interface of ``tracking/trackers.py`` (``reset()``,
    ``scan_deg(k)``, ``step(reading, u_applied)``, ``coast(u_applied, gimbal_rate_deg)``,
    ``axis_view(x, axis)``, ``x``, ``nis``; a ``tracking.readings.Reading`` each period). The
    scenario's controllers then read its ``axis_view``.
    """
    s = load_scenario(scenario)
    if overrides is not None and not isinstance(overrides, Mapping):
        raise UserInputError("overrides: expected a mapping of dotted keys to values, such as "
                             "{'water.preset': 'clear_ocean'}, got "
                             f"{type(overrides).__name__} {overrides!r}")
    s = with_overrides(s, seed=seed, controller=controller, duration_s=duration_s,
                       where="simulate()", dotted=overrides)
    if controller_object is not None:
        for required in ("command", "reset"):
            if not callable(getattr(controller_object, required, None)):
                raise UserInputError(f"controller_object: expected a {required}() method")
    if estimator_object is not None:
        missing = [m for m in ("reset", "scan_deg", "step", "coast", "axis_view")
                   if not callable(getattr(estimator_object, m, None))]
        if missing:
            raise UserInputError(f"estimator_object: expected {', '.join(missing)}() methods "
                                 "(the trackers' interface, tracking/registry.py)")
    objects = {"controller": controller_object, "estimator": estimator_object}
    s = dataclasses.replace(s, user_objects=UserObjects(  # recorded as such, by class
        controller=_class_name(controller_object) if controller_object is not None
        else s.user_objects.controller,
        estimator=_class_name(estimator_object) if estimator_object is not None
        else s.user_objects.estimator))
    warn_tilt_stop_crossing(s, "simulate()")  # a TiltStopWarning, before the run
    run = Run(s, **objects)
    trace = run.simulate()
    return Result(scenario=s.resolved(), metrics=run.metrics(complete=True),
                  trace=Columns(trace), _trace=trace, _world=run.world, _objects=objects)


def _class_name(obj) -> str:
    """An object's class as ``module.QualName`` (``__main__.MyLQR``)."""
    cls = type(obj)
    return f"{cls.__module__}.{cls.__qualname__}"


__all__ = ["Columns", "Result", "load_scenario", "scenarios", "simulate", "to_dict"]
