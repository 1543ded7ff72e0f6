"""fresh20 (25 Dec 2026): a harbour link designer's first week, from README.md and docs/
alone (/work/notes/fresh20/: 16 scenario files, 20 misuse files, a dither tracker plugin).
Each test fails before its fix:

- a tracker kind without ``start_from`` (docs/architecture.md's toy tracker, which the
  contract leaves the method optional for: "without it a run never fits first light") that
  searches: the first search that found the light stopped the run with "AttributeError:
  'Three' object has no attribute 'start_from'" (exit 1, the simulator's traceback; 23 of
  the zoo's 42 tune runs of the designer's dither tracker failed so); it now restarts from
  its own prior (``reset()``) as it started the run;
- a sweep over an array key (transmitter.position_m = [[3, 0, 2], [6, 0, 2], ...]) drew the
  array's varying entry against an axis named as the whole array; it names the entry.
"""

from pathlib import Path

import pytest
from helpers import plugin_folder, python_with_plugin
from test_fresh_user15 import PLUGIN  # its tracker "f15_three": no start_from, like the toy


@pytest.fixture(scope="module")
def plugin_path(tmp_path_factory) -> Path:
    return plugin_folder(tmp_path_factory.mktemp("plugin20"), "uwoc_f20_kinds",
                         "uwoc-f20-kinds", PLUGIN)


TRACKER = {"estimator.kind": "f15_three", "estimator.search": True}


def test_a_searching_tracker_without_start_from_restarts_from_its_prior(plugin_path,
                                                                        tmp_path):
    """Started 45 deg off a 30 deg half field of view: out of view, so it searches; the
    search finds the light, the supervisor holds the gimbal for the fit's turn and then
    starts the tracker. The run completes (exit 0) and the trace shows the search, the
    light found and the tracker reset there."""
    scenario = tmp_path / "stare.toml"
    scenario.write_text('name = "stare"\nduration_s = 15.0\n[receiver]\n'
                        'initial_pan_deg = 45.0\n[estimator]\nkind = "f15_three"\n'
                        'search = true\n')
    out = tmp_path / "out"
    done = python_with_plugin(plugin_path, "-m", "uwoc_mj", "run", str(scenario), "--out",
                              str(out), cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr and "start_from" not in done.stderr
    import csv

    with open(out / "trace.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 150
    states = [int(float(r["lock_state"])) for r in rows]
    seen = [r["in_view"] in ("1", "1.0", "True", "true") for r in rows]
    assert 2 in states  # SEARCH: started outside the field of view
    assert not seen[0] and any(seen)  # the search found it


def test_the_library_restarts_it_too(plugin_path, tmp_path):
    script = tmp_path / "lib.py"
    script.write_text(
        "import uwoc_mj\n"
        "from uwoc_mj.tracking.supervisor import Supervisor\n"
        "seen = []\n"
        "start = Supervisor._start_tracker\n"
        "def spy(self, *a, **k):\n"
        "    seen.append(hasattr(self.tracker, 'start_from'))\n"
        "    return start(self, *a, **k)\n"
        "Supervisor._start_tracker = spy\n"
        "r = uwoc_mj.simulate('default', duration_s=15.0, overrides={\n"
        f"    **{TRACKER!r}, 'receiver.initial_pan_deg': 45.0}})\n"
        "assert r.trace['t_s'].size == 150\n"
        "assert seen and not any(seen), seen\n"
        "print('restarts', len(seen))\n")
    done = python_with_plugin(plugin_path, str(script), cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("restarts ")


def test_a_sweep_over_an_array_key_names_the_entry_it_plots():
    """transmitter.position_m = [[3, 0, 2], [6, 0, 2]]: the line plot's x is the array's x
    entry (the one that varies), and its axis now says so (it was named as the whole array,
    which reads as the link's length)."""
    from uwoc_mj.outputs import sweep_plots

    rows = [{"transmitter.position_m": t, "controller": "lqr", "seed": "0", "complete": "true",
             "rmse_phi_deg": "1.0", "in_view_fraction": "1.0", "link_up_fraction": "1.0",
             "pointing_loss_db": "0.1", "throughput_bps": "1e6"}
            for t in ("3,0,2", "6,0,2")]
    texts = ["3,0,2", "6,0,2"]
    fig = sweep_plots._lines("transmitter.position_m", texts, [3.0, 6.0], rows, [])
    assert fig.axes[len(sweep_plots.PANELS) - 1].get_xlabel() == "transmitter.position_m[0]"
    assert "against transmitter.position_m[0] " in fig._suptitle.get_text()
    scalar = sweep_plots._lines("water.attenuation_per_m", ["0.4", "0.8"], [0.4, 0.8],
                                [{**r, "water.attenuation_per_m": v}
                                 for r, v in zip(rows, ("0.4", "0.8"), strict=True)], [])
    assert scalar.axes[len(sweep_plots.PANELS) - 1].get_xlabel() == "water.attenuation_per_m"
