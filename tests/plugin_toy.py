"""A plugin package with a toy beam, tracker and controller, read from docs/architecture.md
("A plugin package end to end"), where it is written once: its files (:data:`FILES`), the
wheel a build of them makes (:func:`write_wheel`), and a scenario that names its kinds
(:data:`SCENARIO`). The tests install what the docs show, so the two cannot part."""

import base64
import hashlib
import re
import tomllib
import zipfile
from pathlib import Path

DOCS = Path(__file__).resolve().parent.parent / "docs" / "architecture.md"
#: The words that open the docs' section; its code blocks up to the next heading are the
#: package's pyproject.toml, its module and the scenario, in that order.
SECTION = "A plugin package end to end"


def _docs_blocks() -> tuple[str, str, str]:
    """The section's three code blocks (toml, python, toml), each as the file it shows."""
    text = DOCS.read_text(encoding="utf-8")
    start = text.index(SECTION)
    section = text[start:text.find("\n## ", start)]
    blocks = re.findall(r"^```(\w+)\n(.*?)^```$", section, re.S | re.M)
    languages = tuple(language for language, _ in blocks)
    if languages != ("toml", "python", "toml"):
        raise AssertionError(f"{DOCS}: {SECTION!r}: expected three code blocks (toml, python, "
                             f"toml), got {languages}")
    return tuple(body for _, body in blocks)


PYPROJECT, MODULE, SCENARIO = _docs_blocks()

FILES = {"pyproject.toml": PYPROJECT, "uwoc_toy_kinds/__init__.py": MODULE}


def write_wheel(folder: Path) -> Path:
    """The wheel a build of :data:`FILES` makes (PEP 427; its name, version and entry points
    read from :data:`PYPROJECT`), written by hand: pip installs a wheel without a build
    backend, so this works offline wherever pip does."""
    project = tomllib.loads(PYPROJECT)["project"]
    name, version = project["name"], project["version"]
    stem = f"{name.replace('-', '_')}-{version}"
    points = "".join(f"[{group}]\n" + "".join(f"{k} = {v}\n" for k, v in table.items())
                     for group, table in project["entry-points"].items())
    files = {"uwoc_toy_kinds/__init__.py": MODULE,
             f"{stem}.dist-info/METADATA": f"Metadata-Version: 2.1\nName: {name}\n"
                                           f"Version: {version}\n",
             f"{stem}.dist-info/WHEEL": "Wheel-Version: 1.0\nGenerator: uwoc-mj tests\n"
                                        "Root-Is-Purelib: true\nTag: py3-none-any\n",
             f"{stem}.dist-info/entry_points.txt": points}
    record = []
    for path, text in files.items():
        data = text.encode()
        digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=")
        record.append(f"{path},sha256={digest.decode()},{len(data)}")
    record.append(f"{stem}.dist-info/RECORD,,")
    files[f"{stem}.dist-info/RECORD"] = "\n".join(record) + "\n"
    wheel = folder / f"{stem}-py3-none-any.whl"
    with zipfile.ZipFile(wheel, "w") as archive:
        for path, text in files.items():
            archive.writestr(path, text)
    return wheel
