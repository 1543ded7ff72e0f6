"""Plots of a sweep: the main metrics against each grid key (``DIR/plots/``).

Read from ``DIR/summary.csv`` and ``DIR/sweep.json``, so ``uwoc-mj plot DIR`` redraws them.
For each grid key whose values are numbers (or arrays in which one entry varies, e.g. the
transmitter's x position), one figure ``metrics_vs_<key>.png``: RMS misalignment, link
availability, mean pointing loss and throughput, mean over seeds with the seeds' range (min to
max) as error bars, one line per controller and value of the other grid keys. The range, not
mean ± std: every metric drawn is bounded (a fraction in [0, 1], a loss, an error or a
throughput >= 0) and ± std runs past the bound (a pointing loss below 0 dB when most seeds
held and one lost it); the range stays within what the runs did. For a key whose values
are text (``water.preset``), ``metrics_by_<key>.png``: the same metrics as bars, one per value
and group, with the same range bars; without a grid, ``metrics_by_controller.png`` when there
are two controllers or more to compare (one controller's figure would be a bar a panel: its
mean ± std is summary.md's line, and drawing it would cost the sweep more than its runs).

For every pair of numeric grid keys, availability maps ``availability_<x>_<y>.png`` (one per
controller and value of the other grid keys, named after them): heat maps over the two keys
of the data link's availability (``link_up_fraction``, mean over seeds), both directions' in
a duplex link (``both_up_fraction``), the throughput and the RMS pointing error
(``rmse_pointing_deg``, or pan's ``rmse_phi_deg`` on one axis). Each availability cell also
says in how many of its n seeds the link held (availability >= :data:`HOLD_TARGET`) and the
Clopper-Pearson 95 % interval of the probability that a run holds (:func:`clopper_pearson`,
``scipy.stats.beta``): exact for a binomial count, so with 3 seeds all holding it still says
only that the probability is above 0.29.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from uwoc_mj.errors import UserInputError

#: A run holds the link when its availability reaches this (the maps' count, the envelope's
#: default target).
HOLD_TARGET = 0.95
#: The Clopper-Pearson interval's confidence.
CONFIDENCE = 0.95
#: The availability maps' panels: (metric, fallback metric, title, scale).
MAP_PANELS = (("link_up_fraction", None, "data link up (availability)", 1.0),
              ("both_up_fraction", None, "both directions up", 1.0),
              ("throughput_bps", None, "throughput (Mb/s)", 1e-6),
              ("rmse_pointing_deg", "rmse_phi_deg", "RMS pointing error (deg)", 1.0))

PANELS = (("rmse_phi_deg", "RMS φ (deg)", 1.0), ("in_view_fraction", "in view", 1.0),
          ("link_up_fraction", "data link up", 1.0),
          ("mean_pointing_loss_db", "pointing loss (dB)", 1.0),
          ("throughput_bps", "throughput (Mb/s)", 1e-6))


def _pyplot():
    """matplotlib's pyplot on the Agg backend, imported when a figure is drawn (its import
    costs more than a short sweep's runs: a sweep with nothing to plot does without it)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _entry(texts: list[str]) -> tuple[int, int] | None:
    """(the one varying entry, the entries) of a key's values as written (numbers: one entry),
    or None where they are not numbers of one length or more than one entry varies."""
    try:
        rows = [[float(v) for v in text.split(",")] for text in texts]
    except ValueError:
        return None
    if len({len(r) for r in rows}) != 1:
        return None
    varying = [i for i in range(len(rows[0])) if len({r[i] for r in rows}) > 1]
    if len(varying) > 1:
        return None
    return (varying[0] if varying else 0), len(rows[0])


def _numeric(texts: list[str]) -> list[float] | None:
    """x values for a key's values as written: numbers, or the one varying entry of arrays."""
    entry = _entry(texts)
    if entry is None:
        return None
    return [float(text.split(",")[entry[0]]) for text in texts]


def _axis_label(key: str, texts: list[str]) -> str:
    """The x axis of a key's values: the key, or for arrays the entry plotted
    (``transmitter.position_m[0]``): until fresh20 (25 Dec 2026) a sweep over
    transmitter.position_m = [[3, 0, 2], [6, 0, 2], ...] drew its x entry against an axis
    named as the whole array, which reads as the link's length (0.23 m longer here)."""
    entry = _entry(texts)
    if entry is None or entry[1] == 1:
        return key
    return f"{key}[{entry[0]}]"


def plot_sweep(sweep_dir: Path) -> list[Path]:
    """Draw DIR/plots/metrics_vs_<key>.png for each numeric grid key, metrics_by_<key>.png
    for each grid key of text values (metrics_by_controller.png without a grid, for two
    controllers or more); return the paths (none when there is nothing to compare)."""
    try:
        plan = json.loads((sweep_dir / "sweep.json").read_text())
        with (sweep_dir / "summary.csv").open(newline="") as handle:
            rows = [r for r in csv.DictReader(handle) if r.get("complete", "true") == "true"]
    except (OSError, ValueError) as error:
        raise UserInputError(f"{sweep_dir}: expected a sweep folder with sweep.json and "
                             f"summary.csv ({error})") from None
    keys = list(plan.get("grid", {}))
    out = sweep_dir / "plots"
    paths = []
    numeric = {}
    controllers = sorted({r["controller"] for r in rows})
    if not keys and len(controllers) > 1:
        paths.append(_save(_bars("controller", controllers, rows, []),
                           out / "metrics_by_controller.png"))
    for key in keys:
        texts = sorted({r[key] for r in rows}, key=lambda s: _numeric([s]) or [0.0])
        xs = _numeric(texts)
        others = [k for k in keys if k != key]
        if xs is None:  # text: in the grid's own order (not a set's, which varies by run)
            order = [v for v in plan["grid"][key] if isinstance(v, str)]
            texts = sorted(texts, key=lambda t: (order.index(t) if t in order else len(order),
                                                 t))
            if texts:
                paths.append(_save(_bars(key, texts, rows, others),
                                   out / f"metrics_by_{key}.png"))
            continue
        if len(texts) < 2:
            continue
        numeric[key] = [t for _, t in sorted(zip(xs, texts, strict=True))]
        paths.append(_save(_lines(key, texts, xs, rows, others), out / f"metrics_vs_{key}.png"))
    return paths + _maps(rows, keys, numeric, out)


def clopper_pearson(k: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """The exact (Clopper-Pearson) interval of a binomial probability from k successes in n
    trials: the beta distribution's alpha/2 and 1 - alpha/2 quantiles (0 and 1 at the ends)."""
    from scipy.stats import beta

    if n <= 0:
        return 0.0, 1.0
    alpha = 1.0 - confidence
    lo = 0.0 if k == 0 else float(beta.ppf(alpha / 2, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(1 - alpha / 2, k + 1, n - k))
    return lo, hi


def held(rows: list[dict], target: float = HOLD_TARGET) -> tuple[int, int]:
    """(runs whose availability reached ``target``, runs with an availability)."""
    values = [float(r["link_up_fraction"]) for r in rows
              if r.get("link_up_fraction") not in ("", None)]
    return sum(v >= target for v in values), len(values)


def _maps(rows: list[dict], keys: list[str], numeric: dict[str, list[str]], out: Path
          ) -> list[Path]:
    """availability_<x>_<y>[_<group>].png for every pair of numeric grid keys."""
    paths = []
    names = [k for k in keys if k in numeric]
    for i, x in enumerate(names):
        for y in names[i + 1:]:
            others = [k for k in keys if k not in (x, y)]
            groups = _groups(rows, others)
            for label, mine in groups:
                suffix = "" if len(groups) == 1 else "_" + label.replace(" ", "_")
                paths.append(_save(_map(x, y, numeric, mine, label),
                                   out / f"availability_{x}_{y}{suffix}.png"))
    return paths


def _cell_mean(rows: list[dict], metric: str, fallback: str | None, scale: float) -> float:
    values = []
    for r in rows:
        text = r.get(metric)
        if text in ("", None) and fallback is not None:
            text = r.get(fallback)
        if text not in ("", None):
            values.append(float(text) * scale)
    return float(np.mean(values)) if values else math.nan


def _map(x: str, y: str, numeric: dict[str, list[str]], rows: list[dict], label: str):
    """The heat maps of one group over keys ``x`` and ``y`` (their values' indices on the
    axes, labelled with the values)."""
    xs, ys = numeric[x], numeric[y]
    panels = [p for p in MAP_PANELS if any(r.get(p[0]) not in ("", None) for r in rows)
              or p[1] is not None]
    fig, axes = _pyplot().subplots(1, len(panels), figsize=(4.6 * len(panels), 4.2), squeeze=False)
    for ax, (metric, fallback, title, scale) in zip(axes[0], panels, strict=True):
        grid = np.full((len(ys), len(xs)), np.nan)
        texts = {}
        for j, ty in enumerate(ys):
            for i, tx in enumerate(xs):
                cell = [r for r in rows if r[x] == tx and r[y] == ty]
                grid[j, i] = _cell_mean(cell, metric, fallback, scale) if cell else math.nan
                if not cell or not math.isfinite(grid[j, i]):
                    continue
                texts[i, j] = f"{grid[j, i]:.2f}"
                if metric == "link_up_fraction":
                    k, n = held(cell)
                    lo, hi = clopper_pearson(k, n)
                    texts[i, j] += f"\n{k}/{n} held\n[{lo:.2f}, {hi:.2f}]"
        fractions = metric.endswith("_fraction")
        image = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis",
                          vmin=0.0 if fractions else None, vmax=1.0 if fractions else None)
        for (i, j), text in texts.items():  # light text on the dark half of the colour map
            dark = image.norm(grid[j, i]) < 0.5
            ax.text(i, j, text, ha="center", va="center", fontsize=7,
                    color="white" if dark else "black")
        fig.colorbar(image, ax=ax, shrink=0.8)
        ax.set_xticks(range(len(xs)), [_short(t) for t in xs], rotation=30, fontsize=7)
        ax.set_yticks(range(len(ys)), [_short(t) for t in ys], fontsize=7)
        ax.set_xlabel(x, fontsize=8)
        ax.set_ylabel(y, fontsize=8)
        ax.set_title(title, fontsize=9)
    fig.suptitle(f"{label}: mean over seeds; availability cells: runs held (>= "
                 f"{HOLD_TARGET:g}) and the Clopper-Pearson {CONFIDENCE:.0%} interval",
                 fontsize=9)
    return fig


def _short(text: str) -> str:
    return text if len(text) <= 10 else text[:9] + "…"


def _groups(rows: list[dict], others: list[str]) -> list[tuple[str, list[dict]]]:
    """(label, rows) per controller and value of the other grid keys."""
    def of(r):
        return (r["controller"], *(r[k] for k in others))

    out = []
    for group in sorted({of(r) for r in rows}):
        label = " ".join([group[0]] + [f"{k}={v}" for k, v in zip(others, group[1:],
                                                                   strict=True)])
        out.append((label, [r for r in rows if of(r) == group]))
    return out


#: The figures' account of their bars.
SPREAD = "mean over seeds, bars: the seeds' min to max"


def _stats(rows: list[dict], key: str, text: str, metric: str, scale: float):
    """(mean, mean - min, max - mean) over seeds of ``metric`` where ``key`` is ``text``: the
    mean and the bar's extents below and above it, so the bar spans the seeds' values and no
    further (within any bound they keep); None when no run there has the metric."""
    values = [float(r[metric]) * scale for r in rows
              if r[key] == text and r.get(metric) not in ("", None)]
    if not values:
        return None
    mean = float(np.mean(values))
    return mean, max(mean - min(values), 0.0), max(max(values) - mean, 0.0)


def _yerr(stats: list[tuple[float, float, float]]) -> list[list[float]]:
    """matplotlib's asymmetric yerr (below, above) of :func:`_stats`' tuples."""
    return [[s[1] for s in stats], [s[2] for s in stats]]


def _lines(key: str, texts: list[str], xs: list[float], rows: list[dict], others: list[str]):
    x_of = dict(zip(texts, xs, strict=True))
    fig, axes = _pyplot().subplots(len(PANELS), 1, figsize=(7, 2.4 * len(PANELS)), sharex=True)
    for label, mine in _groups(rows, others):
        for ax, (metric, ylabel, scale) in zip(axes, PANELS, strict=True):
            points = [(x_of[t], st) for t in texts
                      if (st := _stats(mine, key, t, metric, scale)) is not None]
            ax.errorbar([p[0] for p in points], [p[1][0] for p in points],
                        yerr=_yerr([p[1] for p in points]), marker="o", ms=3, capsize=3, lw=1.0,
                        label=label)
            ax.set_ylabel(ylabel)
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    axes[-1].set_xlabel(_axis_label(key, texts))
    fig.suptitle(f"sweep: metrics against {_axis_label(key, texts)} ({SPREAD})", fontsize=10)
    return fig


def _bars(key: str, texts: list[str], rows: list[dict], others: list[str]):
    """A bar per value of ``key`` (text) and group, the seeds' range as error bars."""
    groups = _groups(rows, others) if key != "controller" else [("", rows)]
    width = 0.8 / len(groups)
    fig, axes = _pyplot().subplots(len(PANELS), 1, figsize=(max(7, 1.2 * len(texts)),
                                                      2.4 * len(PANELS)), sharex=True)
    for i, (label, mine) in enumerate(groups):
        for ax, (metric, ylabel, scale) in zip(axes, PANELS, strict=True):
            bars = [(j, st) for j, t in enumerate(texts)
                    if (st := _stats(mine, key, t, metric, scale)) is not None]
            ax.bar([j - 0.4 + width * (i + 0.5) for j, _ in bars], [b[1][0] for b in bars],
                   width * 0.9, yerr=_yerr([b[1] for b in bars]), capsize=3,
                   label=label or None)
            ax.set_ylabel(ylabel)
    for ax in axes:
        ax.grid(alpha=0.3, axis="y")
    if any(label for label, _ in groups):
        axes[0].legend(fontsize=7)
    axes[-1].set_xticks(range(len(texts)), texts, rotation=20 if len(texts) > 4 else 0)
    axes[-1].set_xlabel(key)
    fig.suptitle(f"sweep: metrics by {key} ({SPREAD})", fontsize=10)
    return fig


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(exist_ok=True)
    fig.tight_layout()
    partial = path.with_name(path.name + ".partial.png")
    try:
        fig.savefig(partial, dpi=100)
        partial.replace(path)
    finally:  # a full disk, Ctrl-C: no half-drawn PNG
        _pyplot().close(fig)
        partial.unlink(missing_ok=True)
    return path
