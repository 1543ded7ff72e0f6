"""Video cost: the bare MuJoCo renderer against the full pipeline (beam, overlay, H.264).

    MUJOCO_GL=egl python benchmarks/video_speed.py [--frames 90] [--size 1280x720]

Renders the default scenario's first frames from the overview camera at the video's settings
(shadows off, the scene's underwater fog on), both ways, interleaved, and prints frames per
second after the first frame (the steady rate; the pipeline's set-up is printed apart) and
their ratio.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

from uwoc_mj.outputs.gl import ensure_gl_backend
from uwoc_mj.outputs.video import render_video
from uwoc_mj.scenario import Scenario
from uwoc_mj.sim.loop import ClosedLoop, FrameLog
from uwoc_mj.sim.world import World


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=90)
    parser.add_argument("--size", default="1280x720")
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()
    width, height = (int(v) for v in args.size.split("x"))
    ensure_gl_backend()
    world = World(Scenario(duration_s=args.frames / 30.0))
    loop = ClosedLoop(world, np.random.default_rng(0))
    frames = FrameLog(30.0)
    trace = loop.run(frames=frames)
    times, qpos = frames.arrays()
    columns = {name: trace.column(name) for name in ("t_s", "v_d", "phi_rad", "los",
                                                     "pointing_loss_db")}
    model = world.model
    model.vis.global_.offwidth, model.vis.global_.offheight = width, height
    camera = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, "overview")
    bare, full, setup = [], [], []
    for _ in range(args.repeats):
        data = mujoco.MjData(model)
        with mujoco.Renderer(model, height, width) as renderer:
            # The same settings as the video's renderer: shadows off, the scene's fog on.
            renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
            renderer.scene.flags[mujoco.mjtRndFlag.mjRND_FOG] = True
            done = []
            for q in qpos:
                data.qpos[:] = q
                mujoco.mj_forward(model, data)
                renderer.update_scene(data, camera=camera)
                renderer.render()
                done.append(time.perf_counter())
            bare.append((len(done) - 1) / (done[-1] - done[0]))
        with tempfile.TemporaryDirectory() as tmp:
            done = []
            stats = render_video(model, times, qpos, columns, Path(tmp) / "v.mp4", width=width,
                                 height=height,
                                 progress=lambda i, n, done=done: done.append(time.perf_counter()))
            full.append((len(done) - 1) / (done[-1] - done[0]))
            setup.append(stats["wall_time_s"] - (done[-1] - done[0]))
    print(f"{len(qpos)} frames at {width}x{height}, frames per second after the first (best "
          f"of {args.repeats}): bare renderer {max(bare):.1f}, video pipeline (beam, overlay, "
          f"H.264) {max(full):.1f}, ratio {max(full) / max(bare):.2f}; the pipeline's set-up "
          f"and finish (GL context, encoder, the first frame, flush) {min(setup):.2f} s")


if __name__ == "__main__":
    main()
