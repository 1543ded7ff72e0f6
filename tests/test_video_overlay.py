"""The video's text box keeps clear of the robots at every size (fresh19: at 640x360 a duplex
run's box, 12 lines high, covered the receiver): its footprint (the pixels the box changes,
the frame drawn with and without it) never meets the receiver's image, computed here from the
overview camera's own angles and MuJoCo's fovy (not the renderer's projection)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from uwoc_mj.outputs import video
from uwoc_mj.outputs.video import FrameRenderer, overlay_of, subtree_geoms
from uwoc_mj.resources import find_scenario
from uwoc_mj.scenario import load, with_overrides
from uwoc_mj.sim.loop import TRACE_COLUMNS, ClosedLoop, FrameLog
from uwoc_mj.sim.world import World

#: The sizes: the default (1280x720), fresh19's (640x360, docs/design.md's), and a quarter.
SIZES = ((1280, 720), (640, 360), (320, 180))


@pytest.fixture(scope="module", params=["duplex", "default"])
def run(request):
    """1 s of a shipped scenario (duplex: the most lines in the box), its states at 2 fps."""
    s = with_overrides(load(find_scenario(request.param)), duration_s=1.0, where="<test>")
    world = World(s)
    frames = FrameLog(2.0)
    loop = ClosedLoop(world, np.random.default_rng(0))
    loop.run(frames=frames)
    times, qpos = frames.arrays()
    return world, times, qpos, {n: loop.trace.column(n) for n in TRACE_COLUMNS}


def _sphere_points(centre, radius, n=12):
    """Points on a sphere (a latitude-longitude grid and the poles)."""
    pts = [centre + radius * np.array([0.0, 0.0, s]) for s in (-1.0, 1.0)]
    for lat, lon in itertools.product(np.linspace(-80, 80, n // 2), np.linspace(0, 360, n,
                                                                                  endpoint=False)):
        a, b = math.radians(lat), math.radians(lon)
        pts.append(centre + radius * np.array([math.cos(a) * math.cos(b),
                                               math.cos(a) * math.sin(b), math.sin(a)]))
    return np.array(pts)


def _receiver_pixels(renderer, width, height):
    """The receiver's image's bounding rectangle (x0, y0, x1, y1) from the free camera's
    lookat, distance, azimuth and elevation (MuJoCo's conventions) and the model's fovy: each
    drawn geom's bounding sphere sampled and projected by a pinhole."""
    cam, model, data = renderer._overview, renderer.model, renderer.data
    az, el = math.radians(cam.azimuth), math.radians(cam.elevation)
    forward = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    up = np.array([-math.sin(el) * math.cos(az), -math.sin(el) * math.sin(az), math.cos(el)])
    right = np.cross(forward, up)
    eye = np.array(cam.lookat) - cam.distance * forward
    f = 0.5 * height / math.tan(math.radians(model.vis.global_.fovy) / 2)
    geoms = subtree_geoms(model, video._body_id(model, "rx_base"))
    assert geoms.size > 0
    pts = np.vstack([_sphere_points(data.geom_xpos[g], model.geom_rbound[g]) for g in geoms])
    q = pts - eye
    depth = q @ forward
    assert (depth > 0).all()
    cols = 0.5 * width + f * (q @ right) / depth
    rows = 0.5 * height - f * (q @ up) / depth
    return (max(0, math.floor(cols.min())), max(0, math.floor(rows.min())),
            min(width, math.ceil(cols.max()) + 1), min(height, math.ceil(rows.max()) + 1))


def _footprint(run, width, height, monkeypatch):
    """The frame with its text box, the pixels the box changed, the receiver's rectangle and
    the box the renderer reports."""
    world, times, qpos, trace = run
    with FrameRenderer(world.model, trace, width=width, height=height, first_qpos=qpos[0],
                       **overlay_of(world.scenario)) as renderer:
        drawn = renderer.frame_rgb(qpos[-1], times[-1]).copy()
        box = renderer.text_box
        receiver = _receiver_pixels(renderer, width, height)
        with monkeypatch.context() as m:
            m.setattr(video, "_draw_text_box", lambda *a, **k: None)
            bare = renderer.frame_rgb(qpos[-1], times[-1]).copy()
    # the box darkens what it covers to 0.4 of itself (by 25 levels or more in the frames
    # here); a second render of the same state differs by at most 1 level at a few edges (the
    # GL rasteriser, measured 25 Dec 2026 on EGL)
    change = np.abs(drawn.astype(int) - bare.astype(int)).max(axis=2)
    return change > 4, receiver, box


@pytest.mark.parametrize("size", SIZES)
def test_the_text_box_never_covers_the_receiver(backend, run, size, monkeypatch):
    width, height = size
    changed, (x0, y0, x1, y1), box = _footprint(run, width, height, monkeypatch)
    assert x1 > x0 and y1 > y0  # the receiver is in the frame
    assert changed.any() and box is not None  # a box is drawn
    assert not changed[y0:y1, x0:x1].any(), (size, (x0, y0, x1, y1), box)
    rows, cols = np.nonzero(changed)  # the footprint is the box the renderer says
    assert box[0] <= cols.min() and cols.max() < box[2]
    assert box[1] <= rows.min() and rows.max() < box[3]


def test_the_box_keeps_to_the_top_third_at_640x360_in_columns(backend, run, monkeypatch):
    """fresh19's size: the lines in columns, the box within a third of the frame's height."""
    changed, _, box = _footprint(run, 640, 360, monkeypatch)
    assert box[3] - box[1] <= video._BOX_MAX_HEIGHT_FRACTION * 360
    assert box[1] == 0  # the top: water, above the robots


def test_a_box_that_fits_nowhere_leaves_its_last_lines_out_not_the_subject():
    """Subjects in every corner's way: lines are dropped until a corner is clear, and with
    none clear no box is drawn."""
    image = np.full((180, 320, 3), 200, dtype=np.uint8)
    lines = [(f"line {i} of the overlay", (255, 255, 255)) for i in range(12)]
    low = ((0, 40, 320, 140),)  # a band across the middle: a short box above it fits
    rect = video._draw_text_box(image, lines, avoid=low)
    assert rect is not None and rect[3] <= 40
    assert not (image[40:140] != 200).any()
    everywhere = ((0, 0, 320, 180),)
    image[:] = 200
    assert video._draw_text_box(image, lines, avoid=everywhere) is None
    assert (image == 200).all()
