"""fresh20 (25 Dec 2026): a harbour link designer's first week, from README.md and docs/
alone (/work/notes/fresh20/: 16 scenario files, 20 misuse files, a dither tracker plugin).
Each test fails before its fix:

- a tracker kind without ``start_from`` (docs/architecture.md's toy tracker, which the
  contract leaves the method optional for: "without it a run never fits first light") that
  searches: the first search that found the light stopped the run with "AttributeError:
  'Stare' object has no attribute 'start_from'" (exit 1, the simulator's traceback; 23 of
  the zoo's 42 tune runs of the designer's dither tracker failed so); it now restarts from
  its own prior (``reset()``) as it started the run;
- a sweep over an array key (transmitter.position_m = [[3, 0, 2], [6, 0, 2], ...]) drew the
  array's varying entry against an axis named as the whole array; it names the entry.
"""

from pathlib import Path

import pytest
from helpers import plugin_folder, python_with_plugin

PLUGIN = '''
"""docs/architecture.md's toy tracker (no start_from), searching when lost."""

import math
from dataclasses import dataclass

import numpy as np

from uwoc_mj.config import param
from uwoc_mj.tracking.registry import TRACKERS, TrackerConfig, TrackerKind


@TRACKERS.register("f20_stare")
class Stare(TrackerKind):
    """No scan; believes it is aligned; x1 is the last reading; searches when lost."""

    @dataclass(frozen=True)
    class Config(TrackerConfig):
        search: bool = param(True, doc="search when lost")

    def __init__(self, n_axes=1):
        self.n_axes = n_axes
        self.resets = 0
        self.reset()

    @classmethod
    def from_config(cls, config, context):
        return cls(context.n_axes)

    def reset(self):
        self.x, self.nis = np.zeros(3), math.nan
        self.resets += 1

    def scan_deg(self, k):
        return 0.0, 0.0

    def step(self, reading, u_prev):
        self.x = np.array([reading.v_d, 0.0, 0.0])
        return self.x

    def coast(self, u_prev, gimbal_rate_deg=None):
        return self.x

    def axis_view(self, x, axis=0):
        return x

    def controller_indices(self):
        return (1, 2)

    def axis_model(self):
        return np.array([[1.0, 1.0], [0.0, 1.0]]), np.array([[0.0], [1.0]])
'''


@pytest.fixture(scope="module")
def plugin_path(tmp_path_factory) -> Path:
    return plugin_folder(tmp_path_factory.mktemp("plugin20"), "uwoc_f20_kinds",
                         "uwoc-f20-kinds", PLUGIN)


def test_a_searching_tracker_without_start_from_restarts_from_its_prior(plugin_path,
                                                                        tmp_path):
    """Started 45 deg off a 30 deg half field of view: out of view, so it searches; the
    search finds the light, the supervisor holds the gimbal for the fit's turn and then
    starts the tracker. The run completes (exit 0) and the trace shows the search, the
    light found and the tracker reset there."""
    scenario = tmp_path / "stare.toml"
    scenario.write_text('name = "stare"\nduration_s = 15.0\n[receiver]\n'
                        'initial_pan_deg = 45.0\n[estimator]\nkind = "f20_stare"\n')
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
        "import uwoc_mj, uwoc_f20_kinds\n"
        "from uwoc_mj.tracking.supervisor import Supervisor\n"
        "seen = []\n"
        "start = Supervisor._start_tracker\n"
        "def spy(self, *a, **k):\n"
        "    seen.append(self.tracker.resets)\n"
        "    return start(self, *a, **k)\n"
        "Supervisor._start_tracker = spy\n"
        "r = uwoc_mj.simulate('default', duration_s=15.0, overrides={\n"
        "    'estimator.kind': 'f20_stare', 'receiver.initial_pan_deg': 45.0})\n"
        "assert r.metrics['complete'] if 'complete' in r.metrics else True\n"
        "assert seen and all(n >= 2 for n in seen), seen\n"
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
