"""Where the package's parts are: the shipped models and scenarios (installed or in a source
checkout), the modules behind a subpackage's lazily exported names, and the command that
builds the compiled extensions where they are missing.

An installed wheel carries them inside the package (pyproject maps models/ and scenarios/ to
uwoc_mj/models and uwoc_mj/scenarios); a source checkout has them beside the package.
"""

from __future__ import annotations

import os

TYPE_CHECKING = False  # typing.TYPE_CHECKING, without importing typing
if TYPE_CHECKING:
    from collections.abc import Callable
    from pathlib import Path

# pathlib and importlib are imported where they are used: ``import uwoc_mj`` loads no module
# Python did not start with, and the command takes its signals that much sooner
# (uwoc_mj/__main__.py).
_PACKAGE = os.path.dirname(os.path.realpath(__file__))


def _shipped(folder: str) -> Path:
    from pathlib import Path

    installed = Path(_PACKAGE) / folder
    return installed if installed.is_dir() else installed.parent.parent / folder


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


def shipped_scenarios(long: bool = False) -> dict[str, str]:
    """Shipped scenario names with their one-line descriptions: the first sentence of each
    file's opening comment (at most 110 characters); ``long``: the whole opening comment."""
    found = {}
    for path in sorted(scenarios_dir().glob("*.toml")):
        text = description(path)
        if long:
            found[path.stem] = text
            continue
        end = text.find(". ")
        sentence = text[: end + 1] if end >= 0 else text
        found[path.stem] = sentence if len(sentence) <= 110 else sentence[:107].rstrip() + "..."
    return found


def description(path: Path) -> str:
    """A scenario file's opening comment, its lines joined into one paragraph."""
    words = []
    for line in path.read_text(encoding="utf-8").splitlines():
        if not line.startswith("#"):
            break
        words.append(line.lstrip("#").strip())
    return " ".join(words)


def find_scenario(text: str) -> Path:
    """A scenario file: ``text`` as a path if it is one, else the shipped scenario of that
    name (``two_axis`` or ``two_axis.toml``). Raises UserInputError naming the choices."""
    from pathlib import Path

    from uwoc_mj.errors import UserInputError

    path = Path(text)
    if path.exists():
        return path
    shipped = scenarios_dir() / (path.name if path.suffix == ".toml" else f"{path.name}.toml")
    if path.parent == Path(".") and shipped.is_file():
        return shipped
    from uwoc_mj.config import _did_you_mean

    names = shipped_scenarios()
    hint = _did_you_mean(shipped.stem, names, quote=True) if path.parent == Path(".") else ""
    raise UserInputError(f"{text}: no such scenario file, and no shipped scenario of that name"
                         f"{hint} (shipped: {', '.join(names)})")


def lazy_exports(package: str, exports: dict[str, str]) -> tuple[Callable, list[str]]:
    """A subpackage's ``__getattr__`` and ``__all__`` for names imported on first use (PEP 562).

    ``exports`` maps each public name to the module of ``package`` that defines it.
    """

    def __getattr__(name: str):  # noqa: N807 - the module hook's name
        if name in exports:
            import importlib

            return getattr(importlib.import_module(f"{package}.{exports[name]}"), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    return __getattr__, sorted(exports)


def build_command() -> str:
    """What builds the package's compiled extensions (``setup.py``): in a checkout (setup.py
    beside the package), the in-place build there; else reinstalling the package."""
    from pathlib import Path

    root = Path(_PACKAGE).parent
    if (root / "setup.py").is_file():
        return (f"`cd {root} && python setup.py build_ext --inplace` (or `pip install -e .`; "
                "it needs a C compiler and the Python headers)")
    return ("`pip install --force-reinstall --no-deps .` in uwoc-mj's source folder (it needs "
            "a C compiler and the Python headers)")


def extension_missing(load: Callable, module: str, layout: int, what: str, source: str
                      ) -> str | None:
    """None if the compiled extension ``module`` (built from ``uwoc_mj/<source>``) imports by
    ``load()`` and has this ``layout`` (its C file's argument layout); else what is wrong
    (``what`` it computes: "the Kalman filters' compiled arithmetic") and the command that
    fixes it."""
    try:
        found = load()
    except ImportError:
        return f"{what} ({module}, from uwoc_mj/{source}) is not built: run {build_command()}"
    if found.layout != layout:
        name = source.rsplit("/", 1)[-1]
        return (f"{module} was built from another {name} (layout {found.layout}, expected "
                f"{layout}): rebuild it: {build_command()}")
    return None


def extension_functions(cache: dict, load: Callable, missing: Callable, error: type,
                        names: tuple[str, ...]) -> tuple:
    """The extension's functions ``names`` (loaded once into ``cache``); ``error`` with
    ``missing()``'s reason if it is not built or is stale."""
    if "functions" not in cache:
        problem = missing()
        if problem is not None:
            raise error(problem)
        module = load()
        cache["functions"] = tuple(getattr(module, name) for name in names)
    return cache["functions"]


def optional_extension(cache: dict, module: str, expected: dict[str, int]):
    """The compiled extension ``module`` (loaded once into ``cache``), or None when it is not
    built or any of its attributes ``expected`` (its C file's ``layout``, counts) differs: a
    part whose Python reference computes the same numbers without it. A build from other C
    files (an attribute differs) is stale, not absent: it is not used, and a RuntimeWarning
    (once, when it is loaded) says so and names the command that rebuilds it, which
    ``cache["problem"]`` keeps (a stale build otherwise only runs slower, silently)."""
    if "module" not in cache:
        import importlib

        try:
            found = importlib.import_module(module)
        except ImportError:
            found = None
        if found is not None:
            differ = [f"{name} {getattr(found, name, None)}, expected {value}"
                      for name, value in expected.items()
                      if getattr(found, name, None) != value]
            if differ:
                import warnings

                cache["problem"] = (f"{module} was built from other C files ({'; '.join(differ)})"
                                    f" and is not used (the Python reference runs instead, the"
                                    f" same numbers, slower): rebuild it: {build_command()}")
                warnings.warn(cache["problem"], RuntimeWarning, stacklevel=3)
                found = None
        cache["module"] = found
    return cache["module"]
