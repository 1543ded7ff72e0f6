"""Every shipped scenario run from two source trees, their traces and metrics compared.

    python benchmarks/traces_compare.py OLD_TREE NEW_TREE [--duration-s 2] [NAME ...]

Runs ``uwoc-mj run`` on each ``scenarios/*.toml`` (or the NAMEs given) for ``--duration-s``
from each tree (``PYTHONPATH`` set to it: e.g. ``git archive main | tar -x -C /tmp/old``),
then prints per scenario whether ``trace.csv`` is byte-identical, else, comparing the columns
by name, the first row that differs, the columns that differ and the largest relative
difference of any value in the columns both traces have, and the columns only one has (added
or removed); and the largest relative difference of any metric in ``metrics.json`` (wall time
and the realtime factor left out; a metric only one has is named as added or removed).
A change of implementation may move a trace in the last bits; its metrics should then stay
within 1e-9 relative. Asserts nothing.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

TIMING_KEYS = {"wall_time_s", "realtime_factor"}


def run_all(tree: Path, out: Path, names: list[str], duration_s: float) -> None:
    env = dict(os.environ, PYTHONPATH=str(tree), MUJOCO_GL="disable")
    for name in names:
        done = subprocess.run([sys.executable, "-m", "uwoc_mj", "run",
                               str(tree / "scenarios" / f"{name}.toml"), "--duration-s",
                               str(duration_s), "--out", str(out / name)],
                              env=env, cwd=tree, capture_output=True, text=True)
        if done.returncode not in (0, 1):
            print(f"{tree}: {name} exited {done.returncode}: {done.stderr.strip()[-200:]}")


def _relative(a: float, b: float) -> float:
    if a == b or (math.isnan(a) and math.isnan(b)):
        return 0.0
    return abs(a - b) / max(abs(a), abs(b), 1e-300)


def _flat(d: dict, prefix: str = ""):
    for key, value in d.items():
        if isinstance(value, dict):
            yield from _flat(value, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", value


def compare_traces(a: str, b: str) -> str:
    """Two trace.csv texts compared column by column, by name: identical, or the first row
    and the largest relative difference over the columns both have; the columns only one
    has are named (added to the new, removed from the old), their values not compared."""
    if a == b:
        return "trace identical"
    rows_a, rows_b = a.splitlines(), b.splitlines()
    names_a, names_b = rows_a[0].split(","), rows_b[0].split(",")
    if len(rows_a) != len(rows_b):
        return "trace: row count differs"
    common = [name for name in names_a if name in names_b]
    where_a = [names_a.index(name) for name in common]
    where_b = [names_b.index(name) for name in common]
    first, worst, differ = None, 0.0, set()
    for i, (x, y) in enumerate(zip(rows_a[1:], rows_b[1:], strict=True), start=1):
        u, v = x.split(","), y.split(",")
        pairs = [(n, u[j], v[k]) for n, j, k in zip(common, where_a, where_b, strict=True)
                 if u[j] != v[k]]
        if pairs:
            first = i if first is None else first
            worst = max(worst, *(_relative(float(p), float(q)) for _, p, q in pairs))
            differ.update(n for n, _, _ in pairs)
    added = [name for name in names_b if name not in names_a]
    removed = [name for name in names_a if name not in names_b]
    text = ("trace identical in every shared column" if first is None else
            f"trace differs from row {first} in {', '.join(n for n in common if n in differ)}"
            f", worst relative {worst:.3g}")
    if added:
        text += f" (columns added: {', '.join(added)})"
    if removed:
        text += f" (columns removed: {', '.join(removed)})"
    if not added and not removed and common != names_b:
        text += " (columns reordered)"
    return text


def compare(old: Path, new: Path) -> str:
    trace = compare_traces((old / "trace.csv").read_text(), (new / "trace.csv").read_text())
    ma = dict(_flat(json.loads((old / "metrics.json").read_text())))
    mb = dict(_flat(json.loads((new / "metrics.json").read_text())))
    return f"{trace}; {compare_metrics(ma, mb)}"


def compare_metrics(ma: dict, mb: dict) -> str:
    """The largest relative difference of the metrics both flat dicts have (timing left out;
    a number against text or null is inf), and the metrics only one has."""
    worst, key = 0.0, None
    for k, u in ma.items():
        if k not in mb:
            continue
        v = mb[k]
        if k.split(".")[-1] in TIMING_KEYS or u == v:
            continue
        numbers = all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in (u, v))
        r = _relative(float(u), float(v)) if numbers else math.inf
        if r > worst:
            worst, key = r, k
    text = f"metrics worst relative {worst:.3g}" + (f" ({key})" if key else "")
    added = [k for k in mb if k not in ma]
    removed = [k for k in ma if k not in mb]
    if added:
        text += f" (metrics added: {', '.join(added)})"
    if removed:
        text += f" (metrics removed: {', '.join(removed)})"
    return text


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old", type=Path)
    parser.add_argument("new", type=Path)
    parser.add_argument("names", nargs="*")
    parser.add_argument("--duration-s", type=float, default=2.0)
    args = parser.parse_args()
    names = args.names or sorted(p.stem for p in (args.new / "scenarios").glob("*.toml"))
    with tempfile.TemporaryDirectory(prefix="uwoc-traces-") as scratch:
        root = Path(scratch)
        run_all(args.old.resolve(), root / "old", names, args.duration_s)
        run_all(args.new.resolve(), root / "new", names, args.duration_s)
        for name in names:
            try:
                print(f"{name}: {compare(root / 'old' / name, root / 'new' / name)}")
            except OSError as error:
                print(f"{name}: not compared ({error})")


if __name__ == "__main__":
    main()
