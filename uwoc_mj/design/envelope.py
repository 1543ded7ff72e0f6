"""``uwoc-mj envelope``: where a link holds over two scenario keys, found by adaptive
refinement in fewer runs than the grid it replaces.

A point of the plane (values of the ``x`` and ``y`` keys) *holds* for a controller when the
mean over the seeds of its runs' ``metric`` (the data link's availability,
``link_up_fraction``, by default) reaches ``target``. The search:

1. A coarse grid, ``points`` values a key from A to B (the two keys' cross product), runs as
   a sweep (``sweep.run_sweep``: the same run folders, resume, local processes or Ray).
2. Bisection along the boundary: every edge between neighbouring points of the grid (along x
   at the same y, along y at the same x) whose ends disagree for some controller gets its
   midpoint run; each half whose ends still disagree is bisected again, ``refine`` times.
   Each level is one sweep over its midpoints (``run_sweep(points=...)``).

The boundary is then known to the fine step, (B - A) / ((points - 1) 2^refine), on every line
of the coarse grid, at the cost of the coarse grid and ``refine`` runs per crossing, where the
grid it replaces (the fine step in both keys) has ((points - 1) 2^refine + 1)^2 points. What
it cannot see: a boundary that enters and leaves between two coarse neighbours that agree
(an island smaller than the coarse step), and the boundary between the coarse lines.

``DIR/level-<k>/`` holds each level's sweep (``level-0`` the coarse grid), ``DIR/envelope.csv``
every point run (its level, each controller's mean metric, the seeds that held and their
Clopper-Pearson interval, whether it holds, and what the link-design check said at the head
of its runs: ``check_feasible``, ``check`` and ``check_verdicts``, as a sweep's summary.csv
has them), ``DIR/boundary.csv`` the final brackets (where a
crossing lies, to the fine step), ``DIR/envelope.png`` both, and ``DIR/envelope.json`` the
plan (what ``--resume`` must match).
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

from uwoc_mj import sweep
from uwoc_mj.design.check import run_record
from uwoc_mj.errors import UserInputError
from uwoc_mj.outputs import rundir, verdicts
from uwoc_mj.outputs.sweep_plots import clopper_pearson
from uwoc_mj.scenario import Scenario, to_dict

#: Default coarse values per key and bisection levels.
DEFAULT_POINTS, DEFAULT_REFINE = 5, 3
_AXIS = re.compile(r"^\s*([A-Za-z_][\w.]*?)(?:\[(\d+)\])?\s*=\s*([^:]+):([^:]+)\s*$")


@dataclass(frozen=True)
class Axis:
    """One key of the plane: ``key`` (dotted), ``index`` into a vector key (None: a number),
    from ``lo`` to ``hi``."""

    key: str
    index: int | None
    lo: float
    hi: float

    @property
    def label(self) -> str:
        return self.key if self.index is None else f"{self.key}[{self.index}]"

    @classmethod
    def parse(cls, text: str, flag: str) -> Axis:
        """``KEY=A:B`` or ``KEY[i]=A:B`` (a component of a vector key)."""
        match = _AXIS.match(text)
        try:
            lo, hi = float(match.group(3)), float(match.group(4))
        except (AttributeError, ValueError):
            raise UserInputError(f"{flag} {text!r}: expected KEY=A:B or KEY[i]=A:B with "
                                 "numbers A < B, e.g. water.attenuation_per_m=0.1:2.2") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise UserInputError(f"{flag} {text!r}: expected finite numbers A < B")
        index = None if match.group(2) is None else int(match.group(2))
        return cls(match.group(1), index, lo, hi)

    def value(self, scenario: Scenario, number: float, base=None, where: str = "envelope"):
        """The key's value in a scenario file at ``number``: for a vector's entry, ``base``
        (the scenario's vector when None) with that entry replaced; ``where`` (the file)
        opens an error's message."""
        if self.index is None:
            return number
        base = _get(scenario, self.key, where) if base is None else base
        if not isinstance(base, tuple | list):
            raise UserInputError(f"{where}: {self.label}: expected {self.key} to be a vector "
                                 f"with an entry {self.index}, it is {base!r}")
        if self.index >= len(base):
            raise UserInputError(f"{where}: {self.label}: expected an index 0 to "
                                 f"{len(base) - 1} of {self.key}, a vector of {len(base)}: "
                                 f"{tuple(base)!r}")
        vector = [float(v) for v in base]
        vector[self.index] = number
        return vector


def _get(scenario: Scenario, dotted: str, where: str):
    node = scenario
    for part in dotted.split("."):
        if not hasattr(node, part):
            raise UserInputError(f"{where}: {dotted}: no such scenario key")
        node = getattr(node, part)
    return node


@dataclass
class Envelope:
    """What :func:`find_envelope` found: every point run, the final brackets, the runs it
    took and the runs of the grid it replaces."""

    x: Axis
    y: Axis
    controllers: list[str]
    rows: list[dict]
    brackets: list[dict]
    runs: int
    grid_runs: int
    fine_step: tuple[float, float]

    def summary(self) -> str:
        held = {c: sum(r[f"holds_{c}"] for r in self.rows) for c in self.controllers}
        lines = [f"envelope over {self.x.label} x {self.y.label}: {len(self.rows)} points, "
                 f"{self.runs} runs (the grid it replaces, at the fine step "
                 f"{self.fine_step[0]:.4g} x {self.fine_step[1]:.4g}: {self.grid_runs} runs)"]
        for c in self.controllers:
            lines.append(f"  {c}: holds at {held[c]} of {len(self.rows)} points; "
                         f"{sum(b['controller'] == c for b in self.brackets)} boundary "
                         "crossings bracketed to the fine step")
        return "\n".join(lines)


def find_envelope(scenario: Scenario, out_dir: Path, x: Axis, y: Axis, *, target: float,
                  seeds: list[int], controllers: list[str], jobs: int, where: str,
                  points: int = DEFAULT_POINTS, refine: int = DEFAULT_REFINE,
                  metric: str = "link_up_fraction", resume: bool = False,
                  engine: str = "local", address: str | None = None, stream=None,
                  check: bool = True) -> Envelope:
    """The envelope of ``scenario`` over ``x`` and ``y`` into ``out_dir`` (module docstring);
    ``check``: each run keeps the link-design check made at its head (``run_record``)."""
    if x.label == y.label:
        raise UserInputError(f"--x, --y: expected two different keys, got {x.label} twice")
    if not 0.0 < target <= 1.0:
        raise UserInputError(f"--target: expected a fraction in (0, 1], got {target}")
    if points < 2 or refine < 0:
        raise UserInputError("--points: expected at least 2; --refine: at least 0")
    n_fine = (points - 1) * 2 ** refine + 1
    step = 2 ** refine
    plan = {"scenario": to_dict(scenario), "x": x.__dict__, "y": y.__dict__, "target": target,
            "seeds": list(seeds), "controllers": list(controllers), "points": points,
            "refine": refine, "metric": metric}

    def value(axis: Axis, i: int) -> float:  # 12 digits: folder names without float noise
        return float(f"{axis.lo + (axis.hi - axis.lo) * i / (n_fine - 1):.12g}")

    def point(i: int, j: int) -> dict:  # two entries of one vector key share its value
        out: dict = {}
        for axis, k in ((x, i), (y, j)):
            out[axis.key] = axis.value(scenario, value(axis, k), out.get(axis.key), where)
        return out

    # Every key and value checked (the corners span both ranges) before the folder is made.
    sweep.plan_sweep(scenario, {}, seeds, controllers, where,
                     [point(i, j) for i in (0, n_fine - 1) for j in (0, n_fine - 1)])
    _claim(out_dir, plan, resume)

    decided: dict[tuple[int, int], dict] = {}
    level_of: dict[tuple[int, int], int] = {}
    coarse = [(i, j) for i in range(0, n_fine, step) for j in range(0, n_fine, step)]
    edges = ([((i, j), (i + step, j)) for i, j in coarse if i + step < n_fine]
             + [((i, j), (i, j + step)) for i, j in coarse if j + step < n_fine])
    todo, runs = coarse, 0
    for level in range(refine + 1):
        if not todo:
            break
        results = sweep.run_sweep(
            scenario, out_dir / f"level-{level}", seeds, controllers, jobs,
            where=f"{where} (envelope level {level})", stream=stream,
            grid={key: _unique(point(*ij)[key] for ij in todo)
                  for key in dict.fromkeys((x.key, y.key))},
            points=[point(*ij) for ij in todo],
            resume=resume and (out_dir / f"level-{level}" / "sweep.json").is_file(),
            engine=engine, address=address, head_check=run_record if check else None)
        runs += len(results)
        by_point = _by_lattice(results, x, y, n_fine)
        for ij in todo:
            decided[ij] = _decide(by_point.get(ij, []), controllers, metric, target)
            level_of[ij] = level
        if level == refine:
            break
        split, todo = [], []
        for a, b in edges:
            if _disagree(decided[a], decided[b], controllers):
                mid = ((a[0] + b[0]) // 2, (a[1] + b[1]) // 2)
                split += [(a, mid), (mid, b)]
                todo.append(mid)
        edges, todo = split, list(dict.fromkeys(todo))
    rows = [_row(ij, decided[ij], level_of[ij], x, y, value, controllers)
            for ij in sorted(decided)]
    brackets = [{"controller": c, x.label + "_a": value(x, a[0]), y.label + "_a": value(y, a[1]),
                 x.label + "_b": value(x, b[0]), y.label + "_b": value(y, b[1])}
                for a, b in edges if a in decided and b in decided
                for c in controllers if decided[a][c]["holds"] != decided[b][c]["holds"]]
    grid_runs = n_fine * n_fine * len(seeds) * len(controllers)
    result = Envelope(x, y, list(controllers), rows, brackets, runs, grid_runs,
                      ((x.hi - x.lo) / (n_fine - 1), (y.hi - y.lo) / (n_fine - 1)))
    _write(out_dir, result, target, metric)
    return result


def _unique(values) -> list:
    out = []
    for v in values:
        if v not in out:
            out.append(v)
    return out


def _claim(out_dir: Path, plan: dict, resume: bool) -> None:
    """A new (or empty) folder with the plan in envelope.json; with ``resume``, the folder's
    plan must be this one."""
    path = out_dir / "envelope.json"
    text = json.dumps(plan, indent=2, sort_keys=True) + "\n"
    if resume:
        try:
            stored = path.read_text()
        except OSError:
            raise UserInputError(f"{out_dir}: --resume: expected an envelope's folder with "
                                 "envelope.json") from None
        if json.loads(stored) != json.loads(text):
            raise UserInputError(f"{out_dir}: --resume: the plan differs from the envelope in "
                                 "this folder (resume it as it was started, or use a new --out)")
        return
    if out_dir.exists() and (not out_dir.is_dir() or any(out_dir.iterdir())):
        raise UserInputError(f"{out_dir}: --out: expected a new or empty folder (--resume to "
                             "continue the envelope there)")
    out_dir.mkdir(parents=True, exist_ok=True)
    rundir.write_atomic(path, text)


def _by_lattice(results: list[dict], x: Axis, y: Axis, n_fine: int) -> dict:
    """The finished runs of a level by their point's lattice indices, read back from the grid
    values the sweep attached to each (as written: a vector's entries comma-joined)."""
    out: dict[tuple[int, int], list[dict]] = {}
    for r in results:
        if not r.get("complete", True) or "grid" not in r:
            continue
        ij = tuple(round((float(r["grid"][a.key].split(",")[a.index or 0]) - a.lo)
                         / (a.hi - a.lo) * (n_fine - 1)) for a in (x, y))
        out.setdefault(ij, []).append(r)
    return out


def _decide(mine: list[dict], controllers: list[str], metric: str, target: float) -> dict:
    """Per controller: the mean of ``metric`` over the point's seeds, the seeds that reached
    ``target`` and whether the mean does; what the link-design check said at the head of
    the point's runs (``verdicts.table_cells``, as a sweep's summary.csv has it)."""
    out = {}
    for c in controllers:
        runs = [r for r in mine if r["controller"] == c]
        values = [float(r[metric]) for r in runs if r.get(metric) is not None]
        mean = sum(values) / len(values) if values else math.nan
        k = sum(v >= target for v in values)
        lo, hi = clopper_pearson(k, len(values))
        out[c] = {"mean": mean, "held": k, "runs": len(values), "ci_lo": lo, "ci_hi": hi,
                  "holds": bool(values) and mean >= target,
                  "check": verdicts.table_cells(r.get(verdicts.KEY) for r in runs)}
    return out


def _disagree(a: dict, b: dict, controllers: list[str]) -> bool:
    return any(a[c]["holds"] != b[c]["holds"] for c in controllers)


def _row(ij, decided: dict, level: int, x: Axis, y: Axis, value, controllers) -> dict:
    row = {x.label: value(x, ij[0]), y.label: value(y, ij[1]), "level": level}
    for c in controllers:
        d = decided[c]
        row |= {f"mean_{c}": d["mean"], f"held_{c}": d["held"], f"runs_{c}": d["runs"],
                f"ci_lo_{c}": d["ci_lo"], f"ci_hi_{c}": d["ci_hi"], f"holds_{c}": d["holds"]}
        row |= {f"{column}_{c}": cell
                for column, cell in zip(verdicts.TABLE_COLUMNS, d["check"], strict=True)}
    return row


def _csv(rows: list[dict]) -> str:
    table = io.StringIO(newline="")
    if rows:
        writer = csv.DictWriter(table, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return table.getvalue()


def _write(out_dir: Path, env: Envelope, target: float, metric: str) -> None:
    rundir.write_atomic(out_dir / "envelope.csv", _csv(env.rows))
    header = ["controller"] + [f"{a.label}_{end}" for end in "ab" for a in (env.x, env.y)]
    rundir.write_atomic(out_dir / "boundary.csv",
                        _csv(env.brackets) or ",".join(header) + "\n")
    _plot(out_dir / "envelope.png", env, target, metric)


def _plot(path: Path, env: Envelope, target: float, metric: str) -> None:
    import matplotlib.pyplot as plt

    fig = envelope_figure(env, target, metric)
    partial = path.with_name(path.name + ".partial.png")
    try:
        fig.savefig(partial, dpi=100)
        partial.replace(path)
    finally:
        plt.close(fig)
        partial.unlink(missing_ok=True)


def envelope_figure(env: Envelope, target: float, metric: str):
    """envelope.png's figure: each controller's points (holds, fails) and the boundary's
    brackets, the legend under the plane (inside it, it hid a corner's point: fresh17)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(env.controllers), figsize=(6 * len(env.controllers), 5),
                             squeeze=False)
    xl, yl = env.x.label, env.y.label
    for ax, c in zip(axes[0], env.controllers, strict=True):
        for holds, colour, name in ((True, "tab:green", "holds"), (False, "tab:red", "fails")):
            pts = [r for r in env.rows if r[f"holds_{c}"] == holds]
            ax.scatter([r[xl] for r in pts], [r[yl] for r in pts], s=[36 / (1 + r["level"])
                                                                        for r in pts],
                       c=colour, label=f"{name} ({len(pts)})", edgecolors="none")
        mids = sorted(((b[f"{xl}_a"] + b[f"{xl}_b"]) / 2, (b[f"{yl}_a"] + b[f"{yl}_b"]) / 2)
                      for b in env.brackets if b["controller"] == c)
        if mids:
            ax.scatter(*zip(*mids, strict=True), marker="x", c="k", s=30,
                       label="boundary (to the fine step)")
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.set_title(f"{c}: {metric} >= {target:g} (mean over seeds)", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=3,
                  frameon=False)
    fig.suptitle(f"envelope: {env.runs} runs (the grid it replaces: {env.grid_runs})",
                 fontsize=10)
    fig.tight_layout()
    return fig
