"""Where the package's parts are: the shipped models and scenarios (installed or in a source
checkout), and the modules behind a subpackage's lazily exported names.

An installed wheel carries them inside the package (pyproject maps models/ and scenarios/ to
uwoc_mj/models and uwoc_mj/scenarios); a source checkout has them beside the package.
"""

from __future__ import annotations

from collections.abc import Callable
from importlib import import_module
from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent


def _shipped(folder: str) -> Path:
    installed = _PACKAGE / folder
    return installed if installed.is_dir() else _PACKAGE.parent / folder


def models_dir() -> Path:
    """The folder holding scene.xml, transmitter/ and receiver/."""
    return _shipped("models")


def scenarios_dir() -> Path:
    """The folder of shipped scenarios (default.toml, paper_table1.toml, ...)."""
    return _shipped("scenarios")


def scene_path() -> Path:
    return models_dir() / "scene.xml"


def default_scenario_path() -> Path:
    return scenarios_dir() / "default.toml"


def lazy_exports(package: str, exports: dict[str, str]) -> tuple[Callable, list[str]]:
    """A subpackage's ``__getattr__`` and ``__all__`` for names imported on first use (PEP 562).

    ``exports`` maps each public name to the module of ``package`` that defines it.
    """

    def __getattr__(name: str):  # noqa: N807 - the module hook's name
        if name in exports:
            return getattr(import_module(f"{package}.{exports[name]}"), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    return __getattr__, sorted(exports)
