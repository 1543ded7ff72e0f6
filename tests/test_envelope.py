"""``uwoc-mj envelope``: the boundary where the link holds, found by bisection along it in
fewer runs than the grid it replaces, and the same as that grid's within one grid step."""

import csv
import json

import pytest

from uwoc_mj.cli import main
from uwoc_mj.design.envelope import Axis

#: Kekatos et al.'s budget over the water's c and the transmitter's x: the data link holds
#: out to the range the budget gives at each c (a third of a second is enough: the
#: receiver starts 5 deg off in a 30 deg field of view, and the link's state is the power's).
X = "water.attenuation_per_m=0.1:2.3"
Y = "transmitter.position_m[0]=1.5:11.5"
FAST = ["--seeds", "0", "--duration-s", "0.3", "--jobs", "2"]


def _rows(path):
    with path.open(newline="") as handle:
        return list(csv.DictReader(handle))


@pytest.fixture(scope="module")
def envelope(tmp_path_factory):
    out = tmp_path_factory.mktemp("envelope") / "env"
    assert main(["envelope", "kekatos_budget", "--x", X, "--y", Y, "--points", "3",
                 "--refine", "1", *FAST, "--out", str(out)]) == 0
    return out


def test_the_envelope_takes_fewer_runs_than_its_grid_and_finds_its_boundary(
        envelope, tmp_path, capsys):
    rows = _rows(envelope / "envelope.csv")
    assert 9 < len(rows) < 25  # the coarse 3 x 3 and the midpoints of disagreeing edges
    # The grid it replaces: every value at the fine step (0.55 in c, 2.5 m in x), 5 x 5.
    cs = [0.1, 0.65, 1.2, 1.75, 2.3]
    xs = [1.5, 4.0, 6.5, 9.0, 11.5]
    grid = tmp_path / "grid"
    assert main(["sweep", "kekatos_budget", "--grid", f"water.attenuation_per_m={cs}",
                 "--grid", "transmitter.position_m=" + json.dumps([[x, 0.0, 2.0] for x in xs]),
                 "--controllers", "lqr", *FAST, "--out", str(grid)]) == 0
    holds = {(float(r["water.attenuation_per_m"]), float(r["transmitter.position_m"]
                                                         .split(",")[0])):
             float(r["link_up_fraction"]) >= 0.95 for r in _rows(grid / "summary.csv")}
    capsys.readouterr()
    # On every line of the coarse grid the envelope brackets the crossing the full grid has,
    # to one fine step; and the full grid has no crossing there that the envelope missed.
    brackets = _rows(envelope / "boundary.csv")
    for c in (0.1, 1.2, 2.3):  # along x at each coarse c
        line = [holds[c, x] for x in xs]
        flips = [(xs[k], xs[k + 1]) for k in range(4) if line[k] != line[k + 1]]
        found = sorted((float(b["transmitter.position_m[0]_a"]),
                        float(b["transmitter.position_m[0]_b"])) for b in brackets
                       if float(b["water.attenuation_per_m_a"]) == c
                       and float(b["water.attenuation_per_m_b"]) == c)
        assert found == flips, (c, found, flips)
    for x in (1.5, 6.5, 11.5):  # along c at each coarse x
        line = [holds[c, x] for c in cs]
        flips = [(cs[k], cs[k + 1]) for k in range(4) if line[k] != line[k + 1]]
        found = sorted((float(b["water.attenuation_per_m_a"]),
                        float(b["water.attenuation_per_m_b"])) for b in brackets
                       if float(b["transmitter.position_m[0]_a"]) == x
                       and float(b["transmitter.position_m[0]_b"]) == x)
        assert found == flips, (x, found, flips)
    # Every point the envelope ran agrees with the same point of the grid.
    for r in rows:
        key = (float(r["water.attenuation_per_m"]), float(r["transmitter.position_m[0]"]))
        assert (r["holds_lqr"] == "True") == holds[key]


def test_each_point_of_the_envelope_says_what_the_check_said_at_its_runs_head(envelope):
    """envelope.csv's check_feasible_lqr, check_lqr and check_verdicts_lqr are the check's
    record in the point's run folder (its metrics.json's "check", as the sweep's summary.csv
    gives a run's); the budget's far, murky corner refused and its near, clear one passed."""
    from uwoc_mj.outputs import verdicts

    rows = _rows(envelope / "envelope.csv")
    by_folder = {}
    for path in envelope.glob("level-*/*/*/lqr-seed0/metrics.json"):
        c = float(path.parent.parent.parent.name.split("=")[1])
        x = float(path.parent.parent.name.split("=")[1].split(",")[0])
        by_folder[c, x] = json.loads(path.read_text())["check"]
    assert len(by_folder) == len(rows)
    for r in rows:
        rec = by_folder[float(r["water.attenuation_per_m"]),
                        float(r["transmitter.position_m[0]"])]
        assert r["check_feasible_lqr"] == str(rec["feasible"]).lower()
        assert r["check_lqr"] == verdicts.headline(rec)
        assert r["check_verdicts_lqr"] == " | ".join(verdicts.lines(rec))
    corner = {(r["water.attenuation_per_m"], r["transmitter.position_m[0]"]): r for r in rows}
    far, near = corner["2.3", "11.5"], corner["0.1", "1.5"]
    assert far["check_feasible_lqr"] == "false" and far["check_lqr"].startswith("INFEASIBLE")
    assert "INFEASIBLE: " in far["check_verdicts_lqr"]
    assert near["check_feasible_lqr"] == "true" and near["holds_lqr"] == "True"


def test_the_check_cells_of_several_runs_say_a_refusal_and_each_verdict_once():
    """A point's seeds (envelope.csv): refused by any, "false"; passed by all, "true"; one
    unchecked or skipped, ""; each headline and each verdict's line once, in order."""
    from uwoc_mj.outputs import verdicts

    ok = verdicts.record(True, [], 1.0)
    warned = verdicts.record(True, [{"level": "warning", "reason": "r", "change": "c"}], 1.0)
    bad = verdicts.record(False, [{"level": "infeasible", "reason": "far", "change": "nearer"},
                                  {"level": "warning", "reason": "r", "change": "c"}], 1.0)
    assert verdicts.table_cells([ok, ok]) == ("true", "feasible", "")
    assert verdicts.table_cells([warned, bad]) == (
        "false", "feasible, 1 warning / INFEASIBLE (1 verdict), 1 warning",
        "WARNING: r; c | INFEASIBLE: far; nearer")
    assert verdicts.table_cells([ok, None]) == ("", "feasible / not checked", "")
    assert verdicts.table_cells([verdicts.skipped("E: x")]) == ("", "skipped (E: x)", "")
    assert verdicts.table_cells([]) == ("", "", "")


def test_the_envelope_says_how_many_runs_and_resumes(envelope, capsys):
    before = {p: p.stat().st_mtime_ns for p in envelope.rglob("metrics.json")}
    assert main(["envelope", "kekatos_budget", "--x", X, "--y", Y, "--points", "3",
                 "--refine", "1", *FAST, "--out", str(envelope), "--resume"]) == 0
    out = capsys.readouterr()
    assert "runs (the grid it replaces, at the fine step 0.55 x 2.5: 25 runs)" in out.out
    assert "resuming" in out.err
    after = {p: p.stat().st_mtime_ns for p in envelope.rglob("metrics.json")}
    assert after == before  # nothing run again
    assert (envelope / "envelope.png").stat().st_size > 10_000
    assert (envelope / "level-0" / "sweep.json").is_file()
    assert (envelope / "level-1" / "sweep.json").is_file()


def test_a_resume_with_another_plan_or_a_used_folder_is_refused(envelope, tmp_path, capsys):
    assert main(["envelope", "kekatos_budget", "--x", X, "--y", Y, "--points", "4",
                 *FAST, "--out", str(envelope), "--resume"]) == 2
    assert "plan differs" in capsys.readouterr().err
    assert main(["envelope", "kekatos_budget", "--x", X, "--y", Y, *FAST,
                 "--out", str(envelope)]) == 2
    assert "new or empty folder" in capsys.readouterr().err


@pytest.mark.parametrize(("text", "expected"), [
    ("water.attenuation_per_m=2:1", "A < B"), ("water.attenuation_per_m", "KEY=A:B"),
    ("water.attenuation_per_m=a:b", "KEY=A:B"),
])
def test_bad_axes_exit_2(text, expected, tmp_path, capsys):
    assert main(["envelope", "kekatos_budget", "--x", text, "--y", Y, "--out",
                 str(tmp_path / "e")]) == 2
    assert expected in capsys.readouterr().err and not (tmp_path / "e").exists()


def test_a_bad_key_is_refused_naming_it(tmp_path, capsys):
    assert main(["envelope", "kekatos_budget", "--x", "water.attenuation_perm=0:1", "--y", Y,
                 *FAST, "--out", str(tmp_path / "e")]) == 2
    assert "water.attenuation_perm" in capsys.readouterr().err and not (tmp_path / "e").exists()
    assert main(["envelope", "kekatos_budget", "--x", "water.attenuation_per_m=0:30", "--y",
                 Y, *FAST, "--out", str(tmp_path / "e")]) == 2  # c at most 20 /m
    assert "water.attenuation_per_m" in capsys.readouterr().err and not (tmp_path / "e").exists()


def test_two_entries_of_one_vector_key_make_one_value(tmp_path, capsys):
    out = tmp_path / "e"
    assert main(["envelope", "kekatos_budget", "--x", "transmitter.position_m[1]=0:2",
                 "--y", Y, "--points", "2", "--refine", "1", *FAST, "--out", str(out)]) == 0
    rows = _rows(out / "envelope.csv")
    assert {(r["transmitter.position_m[1]"], r["transmitter.position_m[0]"]) for r in rows
            if r["level"] == "0"} == {("0.0", "1.5"), ("0.0", "11.5"), ("2.0", "1.5"),
                                      ("2.0", "11.5")}
    folders = {p.parent.parent.name for p in (out / "level-0").rglob("metrics.json")}
    assert folders == {"transmitter.position_m=1.5,0,2", "transmitter.position_m=11.5,0,2",
                       "transmitter.position_m=1.5,2,2", "transmitter.position_m=11.5,2,2"}


def test_axis_parses_a_vector_entry():
    axis = Axis.parse("transmitter.position_m[1]=-1:2.5", "--y")
    assert (axis.key, axis.index, axis.lo, axis.hi) == ("transmitter.position_m", 1, -1.0, 2.5)


@pytest.mark.parametrize(("text", "expected"), [
    ("transmitter.position_m[5]=1:2",
     "transmitter.position_m[5]: expected an index 0 to 2 of transmitter.position_m, a vector "
     "of 3: (5.5, 0.0, 2.0)"),
    ("water.attenuation_per_m[0]=0.1:2.3", "water.attenuation_per_m[0]: expected "
     "water.attenuation_per_m to be a vector with an entry 0, it is 0.398"),
])
def test_a_vector_index_the_key_lacks_is_refused_naming_the_file(text, expected, tmp_path,
                                                                  capsys):
    """The entry's error named the key but not the scenario file it was checked against."""
    from uwoc_mj.resources import find_scenario

    assert main(["envelope", "kekatos_budget", "--x", text, "--y", Y, *FAST,
                 "--out", str(tmp_path / "e")]) == 2
    err = capsys.readouterr().err
    assert f"error: {find_scenario('kekatos_budget')} (envelope): {expected}" in err
    assert "Traceback" not in err and not (tmp_path / "e").exists()
