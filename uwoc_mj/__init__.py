"""uwoc-mj: physics-embodied beam alignment for underwater optical wireless links.

The paper's EKF and LQR (Alalwan et al., IEEE Photonics Journal 12(6), 2020) close the loop
around a MuJoCo model of two robots; docs/architecture.md has the layout and the data flow.

As a library (docs/api.md)::

    import uwoc_mj
    result = uwoc_mj.simulate("default", seed=1)
    result.metrics["rmse_phi_deg"]

The library names are imported on first use, so the command line starts quickly.
"""

from uwoc_mj.resources import lazy_exports

__version__ = "0.1.0"

_EXPORTS = {"simulate": "api.library", "load_scenario": "api.library",
            "scenarios": "api.library", "Result": "api.library", "AlignEnv": "api.env"}
__getattr__, __all__ = lazy_exports(__name__, _EXPORTS)


def _register_env() -> None:
    """``import uwoc_mj`` registers ``uwoc_mj/Align-v0`` with Gymnasium (docs/api.md)."""
    try:
        import gymnasium
    except ImportError:  # the library and the CLI work without it
        return
    if "uwoc_mj/Align-v0" not in gymnasium.envs.registry:
        gymnasium.register(id="uwoc_mj/Align-v0", entry_point="uwoc_mj.api.env:AlignEnv")


_register_env()
