"""The link-design check's verdicts as a run keeps them: metrics.json's ``"check"``.

``uwoc-mj run`` (and each run of ``sweep`` and ``envelope``) checks its scenario before it
runs (``design/check.py``, on the run's own compiled world, the first
``MOTION_SIMULATION_S`` of the motion) and keeps what the check said with the run's metrics,
so that a run folder opened later says why a link that failed could not work:

- ``check.feasible``: true when no verdict says the link cannot work, false when one does,
  null when the check could not be made (``check.skipped`` says why: a user's kind, say);
- ``check.verdicts``: each verdict as ``{"level": "infeasible" | "warning", "reason": ...,
  "change": ...}``, ``change`` naming the keys to change, in the order the check prints them;
- ``check.motion_s``: the seconds of motion the check simulated (null: none, a run under
  ``MOTION_MIN_PERIODS`` control periods).
- ``check.beyond``: where the run went on past that window, the motion as the run's hulls
  moved within it and beyond it (``outputs/metrics.py``'s ``motion_beyond_window``: the
  line of sight's bearing rate, the distance), and whether the rest ``differs``: the summary
  then says the verdicts judged the window only (:func:`beyond_line`).

The same record is printed again in the run's summary when the run fell short
(:func:`summary_lines`), drawn on states.png (:func:`headline`), logged to the Rerun
recording (``events/check``) and written per run in a sweep's summary.csv and summary.md.
A run made without the check (``uwoc_mj.simulate``, a folder from before it) has no
``"check"``. Nothing here imports more than the standard library.
"""

from __future__ import annotations

#: metrics.json's key for the record.
KEY = "check"
INFEASIBLE, WARNING = "infeasible", "warning"
#: :func:`severity` of a record with nothing against the link.
FEASIBLE = "feasible"

#: A run fell short where it was in view, its data link up or (duplex) both ways up less of
#: the time than this: the summary prints the check's verdicts again (the zoo's "held").
HELD_FRACTION = 0.9

#: The measures a run falls short on: (metrics.json key, the words for it).
SHORTFALL_METRICS = (("in_view_fraction", "in view"), ("link_up_fraction", "data link up"),
                     ("both_up_fraction", "both ways up"))

#: How much of the first verdict states.png shows (characters: one line at its width).
PLOT_REASON_CHARS = 150


def verdict_line(level: str, reason: str, change: str) -> str:
    """One verdict as ``uwoc-mj check`` and a run's head print it."""
    return f"{level.upper()}: {reason}; {change}"


def record(feasible: bool, verdicts: list[dict], motion_s: float | None) -> dict:
    """The record a run keeps (module docstring)."""
    return {"feasible": bool(feasible), "verdicts": [dict(v) for v in verdicts],
            "motion_s": motion_s}


def skipped(why: str) -> dict:
    """The record of a check that could not be made (``why``: the error)."""
    return {"feasible": None, "verdicts": [], "motion_s": None, "skipped": why}


def lines(rec: dict) -> list[str]:
    """The verdicts' lines (:func:`verdict_line`)."""
    return [verdict_line(str(v.get("level", "")), str(v.get("reason", "")),
                         str(v.get("change", ""))) for v in rec.get("verdicts", ())]


def counts(rec: dict) -> tuple[int, int]:
    """(infeasible verdicts, warnings)."""
    levels = [v.get("level") for v in rec.get("verdicts", ())]
    return levels.count(INFEASIBLE), levels.count(WARNING)


def severity(rec: dict) -> str:
    """How bad what the check said is, which states.png's colour and the recording's level
    show: :data:`INFEASIBLE` when it says the link cannot work, :data:`WARNING` with a
    warning or when it could not be made (skipped), else :data:`FEASIBLE`."""
    if rec.get("feasible") is False:
        return INFEASIBLE
    if rec.get("feasible") is None or counts(rec)[1]:
        return WARNING
    return FEASIBLE


def headline(rec: dict) -> str:
    """'feasible', 'feasible, 2 warnings', 'INFEASIBLE (3 verdicts), 1 warning' or 'skipped
    (why)': what the check said, in a few words."""
    if rec.get("feasible") is None:
        return f"skipped ({rec.get('skipped') or 'no reason given'})"
    bad, warned = counts(rec)
    warnings = f"{warned} warning{'' if warned == 1 else 's'}" if warned else ""
    if rec["feasible"]:
        return "feasible" + (f", {warnings}" if warnings else "")
    return (f"INFEASIBLE ({bad} verdict{'' if bad == 1 else 's'})"
            + (f", {warnings}" if warnings else ""))


def plot_line(rec: dict) -> str:
    """states.png's text: the headline (and where the verdicts are), and on a second line the
    first verdict, shortened to :data:`PLOT_REASON_CHARS`."""
    verdicts = rec.get("verdicts") or []
    text = f"check before the run: {headline(rec)}"
    if not verdicts:
        return text
    more = len(verdicts) - 1
    first = verdict_line(str(verdicts[0].get("level", "")), str(verdicts[0].get("reason", "")),
                         str(verdicts[0].get("change", "")))
    if len(first) > PLOT_REASON_CHARS:
        first = first[:PLOT_REASON_CHARS - 3].rstrip() + "..."
    return (f"{text} (the first below{f', {more} more' if more else ''}: all in metrics.json's "
            f"\"check\")\n{first}")


def shortfalls(values: dict) -> list[str]:
    """The run's measures under :data:`HELD_FRACTION` ('in view 12.8%'), from its metrics."""
    out = []
    for key, words in SHORTFALL_METRICS:
        value = values.get(key)
        if isinstance(value, (int, float)) and value == value and value < HELD_FRACTION:
            out.append(f"{words} {100 * value:.1f}%")
    return out


def beyond_line(rec: dict) -> str | None:
    """The summary's warning where the motion beyond the check's window differs from the
    window's (``check.beyond``), else None: what moved, and the command that judges it all."""
    beyond = rec.get("beyond")
    if not isinstance(beyond, dict) or not beyond.get("differs"):
        return None
    window, run = beyond["window_s"], beyond["run_s"]
    rate_in, rate_out = beyond.get("rate_window_deg_s"), beyond.get("rate_beyond_deg_s")
    (near_in, far_in), (near_out, far_out) = beyond["distance_window_m"], \
        beyond["distance_beyond_m"]
    moved = []
    if beyond.get("faster"):
        moved.append(f"the line of sight turned {rate_out:.3g} deg/s (95th percentile; "
                     f"{rate_in:.3g} in the window)")
    if beyond.get("farther"):
        moved.append(f"the distance {near_out:.2f}-{far_out:.2f} m ({near_in:.2f}-{far_in:.2f} "
                     "m in the window)")
    return (f"WARNING       the check before the run judged its first {window:g} s of motion "
            f"only, and beyond it ({window:g}-{run:g} s) {' and '.join(moved)}: its verdicts "
            f"may not hold there; `uwoc-mj check --motion-s {run:g}` judges the whole run")


def summary_lines(values: dict) -> list[str]:
    """The run summary's lines of the check (none for a run made without it): one line when
    the run held or the check said nothing; when it fell short (:func:`shortfalls`) and the
    check had verdicts, every verdict again, since the head of the run has scrolled away."""
    rec = values.get(KEY)
    if not isinstance(rec, dict):
        return []
    short = shortfalls(values)
    said = lines(rec)
    if rec.get("feasible") is None:
        return [f"  check         {headline(rec)}"]
    beyond = beyond_line(rec)
    if beyond is not None:
        return [*_summary_lines(rec, values, short, said), f"  {beyond}"]
    return _summary_lines(rec, values, short, said)


def _summary_lines(rec: dict, values: dict, short: list[str], said: list[str]) -> list[str]:
    if short and said:
        return [f"  CHECK         the run fell short ({', '.join(short)}) where the check had "
                f"said before it ran: {headline(rec)}",
                *(f"    {line}" for line in said)]
    if short:
        return [f"  check         feasible before the run: it found no reason for the "
                f"shortfall ({', '.join(short)}){_window(rec, values)}"]
    if said:
        return [f"  check         {headline(rec)} before the run (printed at its head; "
                "metrics.json \"check\")"]
    return ["  check         feasible: no verdict against the link before the run"]


def _window(rec: dict, values: dict) -> str:
    """Where the check's motion covered less of the run than the run simulated (the head of
    a run simulates its first ``MOTION_SIMULATION_S``): the words that say so, and how to
    check the rest; else nothing. A motion the check never saw may be the shortfall's
    reason (a hull the current turns after 20 s: fresh15)."""
    seen, ran = rec.get("motion_s"), values.get("sim_time_s")
    if not (isinstance(seen, (int, float)) and isinstance(ran, (int, float))) or seen >= ran:
        return ""
    return (f"; but it simulated only the run's first {seen:g} s of motion, of {ran:g} s: "
            f"`uwoc-mj check --motion-s {ran:g}` judges it all")


def sweep_cell(rec) -> str:
    """summary.csv's ``check`` column: the headline, or 'not checked'."""
    return headline(rec) if isinstance(rec, dict) else "not checked"


#: A table's columns of the check (a sweep's summary.csv; an envelope's envelope.csv, each
#: with ``_`` + the controller after it): :func:`table_cells`.
TABLE_COLUMNS = ("check_feasible", "check", "check_verdicts")


def table_cells(records) -> tuple[str, str, str]:
    """The check's cells of a table's row (:data:`TABLE_COLUMNS`) for the runs it stands for,
    ``records`` their metrics.json ``"check"`` (None or absent for a run made without it):
    one run's in a sweep's summary.csv, a point's seeds in envelope.csv. ``check_feasible``
    "false" when the check refused any of them, "true" when it passed every one, "" when one
    was not checked or its check skipped; ``check`` the headlines (:func:`sweep_cell`), each
    once, `` / ``-joined; ``check_verdicts`` every verdict's line (:func:`lines`), each once
    in order, `` | ``-joined on one line."""
    records = list(records)
    flags = [rec.get("feasible") if isinstance(rec, dict) else None for rec in records]
    feasible = ("false" if False in flags else
                "true" if flags and all(flag is True for flag in flags) else "")
    said = dict.fromkeys(line.replace("\n", " ") for rec in records if isinstance(rec, dict)
                         for line in lines(rec))
    return (feasible, " / ".join(dict.fromkeys(sweep_cell(rec) for rec in records)),
            " | ".join(said))
