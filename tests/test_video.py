"""The top-down animation: a GIF of a few frames that Pillow opens, the footprint's geometry,
the writers' errors."""
from __future__ import annotations

import numpy as np
import pytest

from forceguide.experiments import video
from forceguide.experiments.video import RobotShape, render


def synthetic_log(seconds: float = 2.0, dt: float = 1e-3) -> dict[str, np.ndarray]:
    """What render reads from a SimLog, as a mapping (like numpy.load of timeseries.npz)."""
    t = np.arange(0.0, seconds, dt)
    n = len(t)
    pose = np.stack([0.4 * t, 0.1 * np.sin(t), 0.2 * t], axis=1)
    wrench = np.tile([8.0, 0.0, 0.3], (n, 1))
    mode = np.where(t < 0.5, 3, 1).astype(np.int8)
    steer = np.where(t[:, None] < 0.5, np.array([-0.785, 0.785, -0.785, 0.785]), 0.0)
    return {"t": t, "pose": pose, "wrench_true": wrench, "mode": mode, "steer_angle": steer}


def test_gif_of_a_few_frames(tmp_path):
    from PIL import Image

    from forceguide.sim import BoxObstacle, corridor_walls

    obstacles = [BoxObstacle((1.0, 0.5), (0.4, 0.4, 0.5), name="box")] + corridor_walls(2.0, 2.0)
    path = render(synthetic_log(), tmp_path / "run.gif", obstacles=obstacles, title="test",
                  reference_path=np.array([[0.0, 0.0], [1.0, 0.2]]), max_frames=5)
    assert path == tmp_path / "run.gif"
    with Image.open(path) as im:
        assert im.format == "GIF"
        assert im.n_frames > 1
        assert im.size[0] > 100 and im.size[1] > 100
    assert not list(tmp_path.glob(".run.gif*"))  # no temporary left behind


def test_frames_follow_fps(tmp_path):
    from PIL import Image

    log = synthetic_log(seconds=0.5)
    render(log, tmp_path / "a.gif", fps=10, dpi=40)
    with Image.open(tmp_path / "a.gif") as im:
        assert im.n_frames == 5  # 0.5 s at 10 frames per simulated second


def test_simulated_log(tmp_path):
    from PIL import Image

    from forceguide.sim import ConstantPush, Push, SimLoop

    loop = SimLoop(person=ConstantPush(Push(force=(10.0, 0.0, 0.0)), start=0.1), laser=False)
    log = loop.run(0.6)
    render(log, tmp_path / "sim.gif", spec=loop.platform.spec, fps=10, dpi=40)
    with Image.open(tmp_path / "sim.gif") as im:
        assert im.n_frames == 6


def test_footprint_geometry():
    shape = RobotShape.default()
    # Mode 1 (all wheels along x): contacts offset along the axle (+-y) from the axes
    contacts = shape.contacts(np.zeros(4))
    np.testing.assert_allclose(contacts[:, 0], shape.axes[:, 0])
    np.testing.assert_allclose(contacts[:, 1], shape.axes[:, 1] + shape.arm_signed)
    chassis = shape.chassis((1.0, 2.0, np.pi / 2))
    np.testing.assert_allclose(chassis[0], [1.0 - shape.half_y, 2.0 + shape.half_x])
    wheels = shape.wheels((0.0, 0.0, 0.0), np.zeros(4))
    assert wheels.shape == (4, 4, 2)
    length = np.ptp(wheels[0][:, 0])
    assert length == pytest.approx(2 * shape.wheel_radius)


def test_bad_suffix(tmp_path):
    with pytest.raises(ValueError, match=r"\.gif or \.mp4"):
        render(synthetic_log(0.2), tmp_path / "run.avi")


def test_mp4_through_the_pinned_imageio_ffmpeg(tmp_path):
    """imageio-ffmpeg is a runtime dependency: MP4 works wherever pip works, no system ffmpeg."""
    import imageio_ffmpeg

    assert video.mp4_writer_available()
    render(synthetic_log(0.3), tmp_path / "run.mp4", fps=10, dpi=40)
    head = (tmp_path / "run.mp4").read_bytes()[:12]
    assert head[4:8] == b"ftyp", head  # an ISO base media (MP4) file
    assert imageio_ffmpeg.get_ffmpeg_exe()


def test_mp4_without_any_ffmpeg_says_to_write_a_gif(tmp_path, monkeypatch):
    monkeypatch.setattr(video, "_ffmpeg_exe", lambda: None)
    with pytest.raises(RuntimeError, match=r"\.gif"):
        render(synthetic_log(0.3), tmp_path / "run.mp4")


def test_empty_log(tmp_path):
    with pytest.raises(ValueError, match="no samples"):
        render({"t": np.zeros(0), "pose": np.zeros((0, 3))}, tmp_path / "x.gif")


def test_render_3d_offscreen(tmp_path):
    """MuJoCo's offscreen renderer, in a child process started with MUJOCO_GL=egl (MuJoCo picks
    its OpenGL backend at import); skipped where no EGL context can be made."""
    import os
    import subprocess
    import sys

    script = f"""
import numpy as np
from forceguide.experiments.video import render_3d
t = np.arange(0.0, 0.3, 1e-3)
log = {{"t": t, "pose": np.stack([0.5 * t, 0 * t, 0 * t], axis=1)}}
try:
    render_3d(log, {str(tmp_path / 'r3d.gif')!r}, fps=10, width=96, height=64)
except Exception as e:
    text = type(e).__name__ + " " + str(e)
    if not any(word in text for word in ("GL", "gl", "display", "Display")):
        raise
    print("NOGL", text)  # no offscreen OpenGL context on this machine
"""
    env = dict(os.environ, MUJOCO_GL="egl")
    proc = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True,
                          timeout=120)
    if "NOGL" in proc.stdout:
        pytest.skip(f"no offscreen OpenGL: {proc.stdout.strip()[-200:]}")
    assert proc.returncode == 0, proc.stderr[-2000:]
    from PIL import Image

    with Image.open(tmp_path / "r3d.gif") as im:
        assert im.n_frames == 3 and im.size == (96, 64)
