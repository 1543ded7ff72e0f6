"""uwoc-mj: physics-embodied beam alignment for underwater optical wireless links.

The paper's EKF and LQR (Alalwan et al., IEEE Photonics Journal 12(6), 2020) close the loop
around a MuJoCo model of two robots; docs/architecture.md has the layout and the data flow.

As a library (docs/api.md)::

    import uwoc_mj
    result = uwoc_mj.simulate("default", seed=1)
    result.metrics["rmse_phi_deg"]

The library names are imported on first use, so the command line starts quickly.
"""

import sys

from uwoc_mj.resources import lazy_exports

__version__ = "0.1.0"

_EXPORTS = {"simulate": "api.library", "load_scenario": "api.library",
            "scenarios": "api.library", "Result": "api.library", "AlignEnv": "api.env",
            "check": "design.check"}
__getattr__, __all__ = lazy_exports(__name__, _EXPORTS)


ENV_ID = "uwoc_mj/Align-v1"
#: Agent steps in an episode of the task's scenario (scenarios/narrow_link.toml: 30 s at
#: 0.1 s, the first tick being reset's); tests/test_env.py checks it.
MAX_EPISODE_STEPS = 299
#: The task as it was before v1 (docs/learning.md): the wide default link, actions in rad/s,
#: a fixed start; no step limit of its own beyond the scenario's duration.
_V0 = {"scenario": "default", "action_unit": "rad_s", "start_error_deg": 0.0,
       "placement_noise_m": 0.0}


def _register_env(gymnasium) -> None:
    # order_enforce=False: the environment raises Gymnasium's ResetNeeded itself for a step
    # or a render before the first reset, as the OrderEnforcing wrapper would (one wrapper
    # less around each step); the environment checker stays the user's choice.
    if ENV_ID not in gymnasium.envs.registry:
        gymnasium.register(id=ENV_ID, entry_point="uwoc_mj.api.env:AlignEnv",
                           vector_entry_point="uwoc_mj.api.vector_env:AlignVectorEnv",
                           max_episode_steps=MAX_EPISODE_STEPS, order_enforce=False)
    if "uwoc_mj/Align-v0" not in gymnasium.envs.registry:
        gymnasium.register(id="uwoc_mj/Align-v0", entry_point="uwoc_mj.api.env:AlignEnv",
                           kwargs=_V0, order_enforce=False)


class _RegisterWhenGymnasiumLoads:
    """Registers the environment right after Gymnasium is first imported, whenever that is:
    importing Gymnasium is slow, and the command line and the library should not pay for an
    environment they do not use (docs/performance.md). A ``sys.meta_path`` finder by its
    ``find_spec`` alone (importlib.abc's base class would cost start-up too), it finds
    nothing itself (the other finders find Gymnasium: it only wraps the loader they return)
    and leaves
    ``sys.meta_path`` once Gymnasium has loaded; a mere look-up (``importlib.util.find_spec``)
    loads nothing and leaves it in place."""

    def __init__(self) -> None:
        self._busy = False

    def find_spec(self, name, path=None, target=None):
        if name != "gymnasium" or self._busy:
            return None
        import importlib.util  # here: importing the package loads nothing new

        self._busy = True  # the look-up below asks every finder again, this one included
        try:
            spec = importlib.util.find_spec(name)
        finally:
            self._busy = False
        loader = getattr(spec, "loader", None)
        if loader is None or not hasattr(loader, "exec_module"):
            return spec
        exec_module = loader.exec_module

        def exec_and_register(module) -> None:
            exec_module(module)
            if self in sys.meta_path:
                sys.meta_path.remove(self)
            try:
                _register_env(module)
            except Exception as error:  # noqa: BLE001 - never break the user's import
                import warnings

                warnings.warn(f"uwoc_mj could not register {ENV_ID} with Gymnasium: {error}",
                              stacklevel=2)

        loader.exec_module = exec_and_register
        return spec


# ``import uwoc_mj`` registers uwoc_mj/Align-v1 and -v0 with Gymnasium (docs/learning.md): now
# if Gymnasium is already imported, else as soon as it is.
if "gymnasium" in sys.modules:
    _register_env(sys.modules["gymnasium"])
elif not any(isinstance(f, _RegisterWhenGymnasiumLoads) for f in sys.meta_path):
    sys.meta_path.insert(0, _RegisterWhenGymnasiumLoads())
