"""Links other users wrote, replayed on today's trackers: every scenario file of a corpus run
with its own tracker, with the belief tracker (where the optics allow it) and with the gimbal
left still (``uwoc_mj.scenario.STILL_GIMBAL``, the zoo's ``--still-all``), same seed, and
counted against issue 29's targets.

    PYTHONPATH=$PWD python benchmarks/unseen.py [FILE_OR_FOLDER ...] [--jobs 2] [--json X]
                                                [--duration-s S] [--causes]

The default corpus is ``benchmarks/unseen/``: the valid scenarios new users wrote from the
docs alone (each file's origin in its header comment; docs/history/zoo.md, "Links other users
wrote"). A folder is searched for ``*.toml``; a file that does not load (a user's misuse,
a plugin kind not installed) is listed as refused with the reason, a sweep as not run.

Per scenario: the optics (``bare``, ``lens_focused`` or ``lens_defocused``, by the spot's
share of the detector, under or over :data:`FOCUSED_SPOT_SHARE`, ``quadrant``), the
transmitter's motion (its drift kind, ``+veh`` on a vehicle, ``+float`` where the receiver
floats), turbulence (a scintillation index > 0), whether the still gimbal starts in view
(``inside``), the link-design check's verdict (``zoo.design_verdict``), the light available
(``zoo.light_at_receiver`` on the tracker's own run, the zoo's figure) and for each run the
share of the run in view (pointing loss < ``zoo.IN_VIEW_LOSS_DB``, the zoo's), the data link
up and, on a duplex link, the uplink up. Then the counts against the targets: in view >= 90 %
per optics group (over every case and over the light-available ones, light >= 90 % of the
run), under turbulence no tracked run less in view than the still gimbal (and the same over
every case), started outside: acquired within 15 s and then held (in view >= 90 % of the rest).
``--causes`` adds, for the belief's runs, ``benchmarks/loss_causes.py``'s classification of
each period out of view while the light is there (search, fit, coast, axis, probe).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import tomllib
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import zoo  # noqa: E402 - the zoo's in-view level, light, groups and targets

CORPUS = Path(__file__).resolve().parent / "unseen"
#: A lens's spot under this share of its detector's diameter is focused (the zoo draws
#: focused spots at 0.1-0.3 of the detector, defocused at 0.6-0.9).
FOCUSED_SPOT_SHARE = 0.5
RUNS = ("own", "belief", "still")


def scenario_files(sources: list[str]) -> list[Path]:
    files: list[Path] = []
    for source in sources:
        p = Path(source)
        files += sorted(p.rglob("*.toml")) if p.is_dir() else [p]
    return files


def describe(path: Path) -> dict:
    """What the file is: ``refused`` (with the reason) where it does not load, ``sweep``
    where it is a study, else its optics, motion, turbulence, axes and tracker."""
    from uwoc_mj import scenario as sc

    row: dict = {"file": str(path), "name": path.stem}
    try:
        if "sweep" in tomllib.loads(path.read_text()):
            return {**row, "status": "sweep"}
        s = sc.load(path)
    except Exception as error:  # noqa: BLE001 - a file that does not load is a result
        return {**row, "status": "refused", "reason": f"{type(error).__name__}: {error}"}
    table = sc.to_dict(s)
    rx, tx = table["receiver"], table["transmitter"]
    optics = rx["optics"] if isinstance(rx["optics"], str) else rx["optics"]["kind"]
    if optics == "lens":
        lens = sc.kind_at(s, "receiver.optics")
        share = lens.spot_diameter_m / lens.detector_diameter_m
        optics = "lens_focused" if share < FOCUSED_SPOT_SHARE else "lens_defocused"
    drift = tx.get("drift", "none")
    motion = drift if isinstance(drift, str) else drift.get("kind", "none")
    if str(tx.get("vehicle", "default")) != "default" or tx.get("mount") == "floating":
        motion += "+veh"
    if rx.get("mount") == "floating":
        motion += "+float"
    return {**row, "status": "ok", "optics": optics, "motion": motion,
            "turbulence": s.channel.scintillation_index > 0.0,
            "duplex": s.link.mode == "duplex", "axes": len(s.receiver.axes),
            "tracker": table["estimator"] if isinstance(table["estimator"], str)
            else table["estimator"]["kind"], "duration_s": s.duration_s}


def run_one(path: str, kind: str, duration_s: float | None) -> dict:
    """One run of the file: ``own`` as written, ``belief`` with ``estimator.kind = "belief"``,
    ``still`` with the gimbal left still."""
    import uwoc_mj
    from uwoc_mj.scenario import STILL_GIMBAL

    over: dict = {"belief": {"estimator.kind": "belief"}, "still": dict(STILL_GIMBAL)}.get(
        kind, {})
    if duration_s is not None:
        over["duration_s"] = duration_s
    started = time.perf_counter()
    try:
        r = uwoc_mj.simulate(path, overrides=over or None)
    except Exception as error:  # noqa: BLE001 - a run the kind refuses is a result
        return {"file": path, "run": kind, "error": f"{type(error).__name__}: {error}"}
    tr = r.trace
    seen = np.asarray(tr["pointing_loss_db"]) < zoo.IN_VIEW_LOSS_DB
    lit = zoo.light_at_receiver(tr, r.scenario)
    t = np.asarray(tr["t_s"])
    first = int(np.argmax(seen)) if seen.any() else None
    after = seen[first:] if first is not None else np.array([], bool)
    out = {"file": path, "run": kind, "in_view": float(seen.mean()),
           "up": float(np.mean(np.asarray(tr["link_up"]) > 0)),
           "light_available": float(lit.mean()),
           "in_view_lit": float(seen[lit].mean()) if lit.any() else None,
           "inside": bool(seen[0]), "acquire_s": float(t[first]) if first is not None else None,
           "held": bool(after.size and after.mean() >= 0.9),
           "lock_states": {int(v): round(float(np.mean(tr["lock_state"] == v)), 3)
                           for v in np.unique(np.asarray(tr["lock_state"]).astype(int))},
           "wall_s": time.perf_counter() - started}
    if "uplink_link_up" in tr.keys():
        up = np.asarray(tr["uplink_link_up"]) > 0
        out["uplink_up"] = float(up.mean())
        out["both_up"] = float(np.mean(up & (np.asarray(tr["link_up"]) > 0)))
        out["uplink_in_view"] = float(np.mean(np.asarray(tr["uplink_pointing_loss_db"])
                                              < zoo.IN_VIEW_LOSS_DB))
    return out


def check_one(path: str) -> dict:
    from uwoc_mj import scenario as sc

    return {"file": path, **zoo.design_verdict(sc.to_dict(sc.load(path)))}


def causes_one(path: str, duration_s: float | None) -> dict:
    """``benchmarks/loss_causes.py``'s classification of the belief's run of the file."""
    import loss_causes

    from uwoc_mj import scenario as sc

    table = sc.to_dict(sc.load(path))
    if duration_s is not None:
        table["duration_s"] = duration_s
    axes = table["receiver"]["axes"]
    case = {"table": table, "info": {"index": 0, "family": "", "motion": "",
                                     "two_axes": len(axes) == 2, "turbulence": False,
                                     "inside": True, "half_fov_deg": math.nan}}
    r = loss_causes.classify(case)
    return {"file": path, "causes": r["causes"], "R_deg": r["R_deg"],
            "beyond_3_std": r["beyond_3_std"], "median_error_deg": r["median_error_deg"],
            "median_std_deg": r["median_std_deg"]}


def replay(rows: list[dict], jobs: int, duration_s: float | None, causes: bool) -> None:
    """Runs every loaded row's three runs (the belief's only where its own tracker is not the
    belief), its check and, with ``causes``, the belief's loss causes; fills the rows in."""
    ok = [r for r in rows if r["status"] == "ok"]
    runs = [(r["file"], k) for r in ok for k in RUNS if not (k == "belief"
                                                            and r["tracker"] == "belief")]
    by_file = {r["file"]: r for r in ok}
    started = time.perf_counter()
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        done = pool.map(run_one, [f for f, _ in runs], [k for _, k in runs],
                        [duration_s] * len(runs))
        checked = pool.map(check_one, [r["file"] for r in ok])
        found = pool.map(causes_one, [r["file"] for r in ok],
                         [duration_s] * len(ok)) if causes else []
        for i, result in enumerate(done):
            by_file[result["file"]][result["run"]] = result
            if (i + 1) % 20 == 0 or i + 1 == len(runs):
                print(f"[unseen] {i + 1}/{len(runs)} runs, {time.perf_counter() - started:.0f} s",
                      file=sys.stderr, flush=True)
        for result in checked:
            by_file[result["file"]]["check"] = zoo.verdict_text(result)
        for result in found:
            by_file[result["file"]]["causes"] = result
    for r in ok:
        if r["tracker"] == "belief":
            r["belief"] = r["own"]


def _cell(run: dict | None, key: str) -> str:
    if run is None:
        return "–"
    if "error" in run:
        return "refused"
    value = run.get(key)
    return "–" if value is None else f"{value:.3f}"


def table_lines(rows: list[dict]) -> list[str]:
    lines = ["| scenario | optics | motion | turb | axes | inside | tracker | light | "
             "in view: own | belief | still | up: own | belief | still | both up (duplex): "
             "own | belief | still | the check |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if r["status"] != "ok":
            continue
        own, bel, still = (r.get(k) for k in RUNS)
        light = own.get("light_available") if own and "error" not in own else None
        both = ([_cell(r.get(k), "both_up") for k in RUNS] if r["duplex"]
                else ["", "", ""])
        lines.append(
            f"| {r['name']} | {r['optics']} | {r['motion']} | "
            f"{'yes' if r['turbulence'] else 'no'} | {r['axes']} | "
            f"{'yes' if still and still.get('inside') else 'no'} | {r['tracker']} | "
            f"{'–' if light is None else f'{light:.2f}'} | "
            + " | ".join(_cell(x, "in_view") for x in (own, bel, still)) + " | "
            + " | ".join(_cell(x, "up") for x in (own, bel, still)) + " | "
            + " | ".join(both) + f" | {r.get('check', '–')} |")
    return lines


def _ran(run: dict | None) -> bool:
    return run is not None and "error" not in run


def count_lines(rows: list[dict]) -> list[str]:
    """The counts against issue 29's targets, for the own trackers and for the belief."""
    ok = [r for r in rows if r["status"] == "ok" and _ran(r.get("still"))]
    lines = ["| optics | runs | cases | light-available | in view >= 90 %: all | "
             "light-available | still, light-available | target | misses, light available "
             "| misses, light not available |", "|---|---|---|---|---|---|---|---|---|---|"]
    verdicts = []
    for kind in ("own", "belief"):
        for group, fams in zoo.GROUPS:
            rows_g = [r for r in ok if r["optics"] in fams and _ran(r.get(kind))]
            if not rows_g:
                continue
            lit = [r for r in rows_g if r[kind]["light_available"] >= zoo.LIGHT_SHARE]
            held = [r for r in lit if r[kind]["in_view"] >= 0.9]
            still_held = sum(r["still"]["in_view"] >= 0.9 for r in lit)
            target = zoo.TARGETS.get(group, 0.90)
            mine = [r["name"] for r in lit if r[kind]["in_view"] < 0.9]
            link = [r["name"] for r in rows_g if r not in lit and r[kind]["in_view"] < 0.9]
            met = "met" if lit and len(held) / len(lit) >= target else "NOT met"
            lines.append(
                f"| {group} | {kind} | {len(rows_g)} | {len(lit)} | "
                f"{sum(r[kind]['in_view'] >= 0.9 for r in rows_g)} | {len(held)} | "
                f"{still_held} | {100 * target:.0f} % ({met if lit else '–'}) | "
                f"{', '.join(mine) or '–'} | {', '.join(link) or '–'} |")
        for label, chosen in (("under turbulence", [r for r in ok if r["turbulence"]]),
                              ("every case", ok)):
            pair = [r for r in chosen if _ran(r.get(kind))]
            below = [r["name"] for r in pair if r[kind]["in_view"] < r["still"]["in_view"]]
            verdicts.append(f"- {kind}, {label} ({len(pair)} cases): in view less than the "
                            f"still gimbal in {len(below)}"
                            + (f": {', '.join(below)}" if below else ""))
        outside = [r for r in ok if _ran(r.get(kind)) and not r["still"]["inside"]
                   and r[kind]["light_available"] >= zoo.LIGHT_SHARE]
        if outside:
            median, share = zoo.acquisition([r[kind] for r in outside])
            verdicts.append(
                f"- {kind}, started outside, light-available ({len(outside)} cases): median "
                f"time to acquire {median:.1f} s, acquired within 15 s and held in "
                f"{100 * share:.0f} % (targets <= 15 s, 90 %): "
                + ", ".join(f"{r['name']} {'held' if r[kind]['held'] else 'not held'}"
                            for r in outside))
    return [*lines, "", *verdicts]


def cause_lines(rows: list[dict]) -> list[str]:
    found = [r for r in rows if "causes" in r]
    if not found:
        return []
    lines = ["", "The belief's periods out of view while the light is there, by cause "
             "(benchmarks/loss_causes.py):", "",
             "| scenario | " + " | ".join(loss_causes_names()) + " | R deg | > 3 std | "
             "median error deg | median std deg |",
             "|---|" + "---|" * (len(loss_causes_names()) + 4)]
    for r in found:
        c = r["causes"]
        if sum(c["causes"].values()) == 0:
            continue
        lines.append(f"| {r['name']} | " + " | ".join(str(c["causes"][k])
                                                    for k in loss_causes_names())
                     + f" | {c['R_deg']:.2f} | {_num(c['beyond_3_std'])} | "
                     f"{_num(c['median_error_deg'])} | {_num(c['median_std_deg'])} |")
    return lines


def _num(value) -> str:
    return "–" if value is None else f"{value:.3f}"


def loss_causes_names() -> tuple[str, ...]:
    import loss_causes

    return loss_causes.CAUSES


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("sources", nargs="*", default=[str(CORPUS)],
                        help="scenario files or folders (default benchmarks/unseen/)")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--duration-s", type=float, help="each run's length (default: the "
                        "file's own)")
    parser.add_argument("--causes", action="store_true", help="classify the belief's losses")
    parser.add_argument("--json", type=Path, help="write every row here")
    args = parser.parse_args()
    rows = [describe(p) for p in scenario_files(args.sources)]
    replay(rows, args.jobs, args.duration_s, args.causes)
    print(f"{sum(r['status'] == 'ok' for r in rows)} scenarios run, "
          f"{sum(r['status'] == 'sweep' for r in rows)} sweeps not run, "
          f"{sum(r['status'] == 'refused' for r in rows)} refused.\n")
    print("\n".join(table_lines(rows)), "\n")
    print("\n".join(count_lines(rows)))
    print("\n".join(cause_lines(rows)))
    for r in rows:
        if r["status"] == "refused":
            print(f"refused: {r['name']}: {r['reason'][:160]}")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
