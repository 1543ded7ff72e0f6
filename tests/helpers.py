"""Small builders shared by the embodied tests."""

from uwoc_mj.scenario import from_dict
from uwoc_mj.sim.loop import simulate
from uwoc_mj.sim.world import World


def scenario(**sections):
    """A scenario from keyword sections: scenario(duration_s=5.0, receiver={...})."""
    return from_dict(sections, "<test>")


def run(**sections):
    world = World(scenario(**sections))
    return world, simulate(world)


def read_video(path):
    """All frames of a video file (BGR arrays) and its (width, height), via OpenCV."""
    import cv2

    capture = cv2.VideoCapture(str(path))
    size = (int(capture.get(cv2.CAP_PROP_FRAME_WIDTH)),
            int(capture.get(cv2.CAP_PROP_FRAME_HEIGHT)))
    frames = []
    while True:
        ok, frame = capture.read()
        if not ok:
            break
        frames.append(frame)
    capture.release()
    return frames, size
