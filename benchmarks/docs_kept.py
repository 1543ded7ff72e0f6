"""Check that a page split into a current page and its history lost no line.

    python benchmarks/docs_kept.py [--base a1ce049] [PAGE ...]

PAGE is a path such as docs/zoo.md (default: docs/trackers.md, docs/zoo.md,
docs/performance.md, README.md). Every non-blank line of the page at BASE must appear, as a
line, in the page now or in docs/history/<name>.md (for README.md: in any docs/history page),
with relative link targets ignored (the history's links are rewritten to resolve from
docs/history/) and a heading's level and its "(..., as it stood at ...)" suffix ignored.
Prints each page's count of old lines, of lines found, and every line not found; exit 1 if
any is missing.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAGES = ["docs/trackers.md", "docs/zoo.md", "docs/performance.md", "README.md"]


def _norm(line: str) -> str:
    line = re.sub(r"\]\([^)]*\)", "]()", line.rstrip())
    line = re.sub(r"docs/history/(\w+\.md)", r"docs/\1", line)  # a citation that moved
    line = re.sub(r"^#+ ", "# ", line)
    return re.sub(r" \(the page's head, as it stood at [0-9a-f]+\)$", "", line)


def missing(page: str, base: str) -> tuple[int, list[str]]:
    old = subprocess.run(["git", "show", f"{base}:{page}"], cwd=ROOT, check=True,
                         capture_output=True, text=True).stdout.splitlines()
    history = ROOT / "docs" / "history"
    homes = [ROOT / page]
    homes += sorted(history.glob("*.md")) if page == "README.md" else [history / Path(page).name]
    found = {_norm(line) for home in homes if home.exists()
             for line in home.read_text().splitlines()}
    lines = [line for line in old if line.strip()]
    return len(lines), [line for line in lines if _norm(line) not in found]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("pages", nargs="*", default=PAGES)
    parser.add_argument("--base", default="a1ce049")
    args = parser.parse_args()
    status = 0
    for page in args.pages:
        count, lost = missing(page, args.base)
        print(f"{page}: {count} non-blank lines at {args.base}, {count - len(lost)} found, "
              f"{len(lost)} missing")
        for line in lost:
            print(f"  missing: {line[:120]}")
        status |= bool(lost)
    return status


if __name__ == "__main__":
    sys.exit(main())
