"""API: uwoc-mj as a library (``simulate``, ``load_scenario``, ``scenarios``, ``Result``) and
the Gymnasium environment, and the Ray engine of sweeps. Orchestration: may import every room;
only ``uwoc_mj`` and the sweep import it.
"""

from uwoc_mj.resources import lazy_exports

_EXPORTS = {"simulate": "library", "load_scenario": "library", "scenarios": "library",
            "Result": "library", "Columns": "library"}
__getattr__, __all__ = lazy_exports(__name__, _EXPORTS)
