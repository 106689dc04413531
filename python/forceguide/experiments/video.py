"""Top-down 2D animation of a simulated run (matplotlib, no display needed).

:func:`render` draws the walls and obstacles, the robot's footprint -- the chassis box
(``SimParams.chassis_half_x/y``) and each wheel as a 2R x width rectangle centred on its ground
contact B_i = A_i + arm_side*L_arm*(-sin b, cos b), turned to its logged steering angle b (the
geometry of ``platform_spec(config)``, the same the simulator and the estimator use) -- its trail,
the applied push as an arrow from P, and the time, mode and push in a corner.

The 1 kHz log is sampled at the video's frame times (``fps`` frames per simulated second, times
``speed``), so a 20 s run is 400 frames at 20 fps. The static picture is drawn once and each
frame blits only the moving artists (see :func:`render` for why not ``FuncAnimation.save``).
Writers: ``.gif`` with Pillow (always available); ``.mp4`` through an ``ffmpeg`` pipe (libx264)
when one is found -- matplotlib's ``animation.ffmpeg_path``, the PATH, or the binary of
``imageio-ffmpeg`` (a runtime dependency, so MP4 works wherever pip works); with none of them a
RuntimeError says to write a ``.gif``.

:class:`RobotShape` (the footprint's polygons) and :func:`draw_obstacles` are
:mod:`.top_view`'s, shared with the static figures (:mod:`.corridor_figures`).
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .runs import atomic_path
from .top_view import (MODE_NAMES, ROBOT_COLOR, RobotShape, _auto_extent, _path_points, draw_obstacles,
                       log_field)

__all__ = ["RobotShape", "draw_obstacles", "render", "render_3d", "mp4_writer_available", "log_field"]

# ------------------------------------------------------------------------------- writers


def _ffmpeg_exe() -> str | None:
    """An ffmpeg executable: matplotlib's configured one, the PATH's, or imageio-ffmpeg's."""
    import shutil

    from matplotlib import rcParams

    configured = rcParams.get("animation.ffmpeg_path", "ffmpeg")
    for candidate in (configured, "ffmpeg"):
        exe = shutil.which(candidate)
        if exe:
            return exe
    try:
        import imageio_ffmpeg  # type: ignore
    except ImportError:
        return None
    try:
        return imageio_ffmpeg.get_ffmpeg_exe()
    except Exception:  # pragma: no cover - broken install
        return None


def mp4_writer_available() -> bool:
    return _ffmpeg_exe() is not None


def _check_writer(path: Path) -> str | None:
    suffix = path.suffix.lower()
    if suffix == ".gif":
        return None
    if suffix == ".mp4":
        exe = _ffmpeg_exe()
        if exe is None:
            raise RuntimeError(
                f"cannot write {path}: .mp4 needs ffmpeg (none on the PATH and imageio-ffmpeg is "
                "not installed); write a .gif instead (Pillow, always available), or install "
                "ffmpeg / `pip install imageio-ffmpeg`")
        return exe
    raise ValueError(f"video path must end in .gif or .mp4, got {path.name!r}")


class _GifSink:
    """Frames into an animated GIF with Pillow: one 128-colour palette, made from sample frames
    (the picture is a few flat colours; a per-frame adaptive palette costs 11 ms a frame, this
    0.5 ms)."""

    def __init__(self, path: Path, fps: int, samples: Sequence[np.ndarray]):
        from PIL import Image

        self.path, self.fps, self.frames = path, fps, []
        montage = Image.fromarray(np.concatenate([f[..., :3] for f in samples], axis=0))
        self.palette = montage.quantize(colors=128, method=Image.Quantize.MEDIANCUT)
        self._dither = Image.Dither.NONE

    def add(self, rgba: np.ndarray) -> None:
        from PIL import Image

        self.frames.append(Image.fromarray(rgba[..., :3]).quantize(palette=self.palette,
                                                                   dither=self._dither))

    def close(self) -> None:
        if not self.frames:
            return
        first, rest = self.frames[0], self.frames[1:]
        first.save(self.path, format="GIF", save_all=True, append_images=rest,
                   duration=int(round(1000 / self.fps)), loop=0, optimize=False)


class _Mp4Sink:
    """Raw RGBA frames piped into ffmpeg (libx264, yuv420p: plays everywhere)."""

    def __init__(self, path: Path, fps: int, exe: str, size: tuple[int, int]):
        import subprocess

        w, h = size
        self.proc = subprocess.Popen(
            [exe, "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgba",
             "-s", f"{w}x{h}", "-r", str(fps), "-i", "-", "-an", "-c:v", "libx264",
             "-pix_fmt", "yuv420p", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-f", "mp4", str(path)],
            stdin=subprocess.PIPE, stderr=subprocess.PIPE)

    def add(self, rgba: np.ndarray) -> None:
        self.proc.stdin.write(np.ascontiguousarray(rgba).tobytes())

    def close(self) -> None:
        _, err = self.proc.communicate()
        if self.proc.returncode != 0:
            tail = err.decode(errors="replace")[-500:]
            raise RuntimeError(f"ffmpeg failed ({self.proc.returncode}): {tail}")


# -------------------------------------------------------------------------------- render


def render(log: Any, out_path: str | Path, *, obstacles: Sequence[Any] = (),
           reference_path: Any = None, title: str = "", fps: int = 20, spec: Any = None,
           config: Any = None, speed: float = 1.0, max_frames: int | None = None,
           dpi: int = 80, force_scale: float = 0.04, trail: bool = True,
           extent: Sequence[float] | None = None) -> Path:
    """Animate a run seen from above and write it to ``out_path`` (.gif or .mp4).

    ``log``: a SimLog (or a mapping with its arrays: t, pose, mode, wrench_true, steer_angle).
    ``obstacles``: Box/CylinderObstacle (walls named ``wall*`` are drawn grey, the rest red).
    ``reference_path``: a ReferencePath or (N, 2) points, drawn dashed. ``spec``/``config``: the
    platform's geometry (default: the default configuration's). ``speed``: simulated seconds
    per video second. ``max_frames``: keep at most this many frames (evenly spread; tests).
    ``force_scale``: arrow length per newton [m/N]. ``extent``: (xmin, xmax, ymin, ymax).
    Returns the path written.

    Speed: the static picture (axes, obstacles, path, title) is drawn once; each frame restores
    it and draws only the moving artists (blitting), about 10 ms a frame. matplotlib's
    ``FuncAnimation.save`` redraws the whole figure two or three times per frame (0.25 s a
    frame measured here with a constrained layout), so it is not used; the frames go to Pillow
    (GIF) or to an ffmpeg pipe (MP4) directly."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Polygon

    out_path = Path(out_path)
    if isinstance(fps, bool) or not isinstance(fps, (int, np.integer)) or fps < 1:
        raise ValueError(f"fps must be a positive integer, got {fps!r}")
    fps = int(fps)
    if not speed > 0:
        raise ValueError(f"speed must be > 0, got {speed!r}")
    exe = _check_writer(out_path)  # fail early on a bad suffix or a missing ffmpeg

    t = log_field(log, "t")
    pose = log_field(log, "pose")
    if t is None or pose is None or len(t) == 0:
        raise ValueError("the log has no samples (t and pose are needed)")
    n = len(t)
    mode = log_field(log, "mode", np.zeros(n, dtype=int))
    wrench = log_field(log, "wrench_true", np.zeros((n, 3)))
    steer = log_field(log, "steer_angle", None)
    if spec is None:
        from forceguide.sim.model import platform_spec

        spec = platform_spec(config)
    shape = RobotShape.from_spec(spec)
    if steer is None:
        steer = np.zeros((n, 4))

    # Frame indices: the log row at each frame time (the 1 kHz log sampled at fps / speed).
    frame_times = np.arange(float(t[0]), float(t[-1]) + 1e-9, speed / fps)
    if max_frames is not None and len(frame_times) > max_frames:
        pick = np.linspace(0, len(frame_times) - 1, max(int(max_frames), 1)).round().astype(int)
        frame_times = frame_times[pick]
    idx = np.clip(np.searchsorted(t, frame_times - 1e-9), 0, n - 1)
    if len(idx) == 0:
        idx = np.array([n - 1])

    if extent is None:
        extent = _auto_extent(shape, pose, obstacles, reference_path)
    aspect = (extent[3] - extent[2]) / max(extent[1] - extent[0], 1e-9)
    width = 7.2
    height = min(max(width * aspect + 0.9, 3.0), 9.0)  # room for the labels and the title
    figure = Figure(figsize=(width, height), dpi=dpi, layout="constrained")
    canvas = FigureCanvasAgg(figure)
    ax = figure.add_subplot()
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.25)
    if title:
        ax.set_title(title, fontsize=9)
    draw_obstacles(ax, obstacles)
    ref = _path_points(reference_path)
    if ref is not None:
        ax.plot(ref[:, 0], ref[:, 1], "k--", linewidth=0.8)
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])

    moving = []
    trail_line, = ax.plot([], [], color=ROBOT_COLOR, linewidth=1.2, alpha=0.8, zorder=3,
                          animated=True)
    moving.append(trail_line)
    chassis = Polygon(shape.chassis(pose[0]), closed=True, facecolor=ROBOT_COLOR, alpha=0.35,
                      edgecolor=ROBOT_COLOR, linewidth=1.2, zorder=4, animated=True)
    heading = Polygon(shape.heading(pose[0]), closed=True, facecolor="white", edgecolor="none",
                      zorder=5, animated=True)
    wheel_patches = [Polygon(rect, closed=True, facecolor="0.1", edgecolor="none", zorder=5,
                             animated=True) for rect in shape.wheels(pose[0], steer[0])]
    for patch in [chassis, heading, *wheel_patches]:
        ax.add_patch(patch)
        moving.append(patch)
    arrow = ax.quiver([pose[0, 0]], [pose[0, 1]], [0.0], [0.0], angles="xy", scale_units="xy",
                      scale=1.0, color="tab:orange", width=0.006, zorder=6, animated=True)
    info = ax.text(0.01, 0.99, "", transform=ax.transAxes, ha="left", va="top", fontsize=9,
                   family="monospace", zorder=7, animated=True,
                   bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "0.7"})
    moving += [arrow, info]

    canvas.draw()                      # the static picture, laid out once
    figure.set_layout_engine("none")   # ... and frozen
    background = canvas.copy_from_bbox(figure.bbox)
    size = canvas.get_width_height()

    def update(k: int) -> None:
        p = pose[k]
        chassis.set_xy(shape.chassis(p))
        heading.set_xy(shape.heading(p))
        for patch, rect in zip(wheel_patches, shape.wheels(p, steer[k])):
            patch.set_xy(rect)
        if trail:
            trail_line.set_data(pose[:k + 1:20, 0], pose[:k + 1:20, 1])
        fx, fy = float(wrench[k, 0]), float(wrench[k, 1])
        c, s = math.cos(p[2]), math.sin(p[2])
        arrow.set_offsets([[p[0], p[1]]])
        arrow.set_UVC([force_scale * (c * fx - s * fy)], [force_scale * (s * fx + c * fy)])
        m = int(mode[k])
        info.set_text(f"t = {float(t[k]):5.2f} s\n{MODE_NAMES.get(m, f'mode {m}')}\n"
                      f"push {math.hypot(fx, fy):4.1f} N, {float(wrench[k, 2]):+5.2f} N m")

    def frame(k: int) -> np.ndarray:
        update(k)
        canvas.restore_region(background)
        for artist in moving:
            ax.draw_artist(artist)
        return np.asarray(canvas.buffer_rgba()).copy()

    out_path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(out_path) as tmp:  # never a half-written video
        if exe is None:
            sink = _GifSink(tmp, fps, [frame(int(idx[0])), frame(int(idx[len(idx) // 2])),
                                       frame(int(idx[-1]))])
        else:
            sink = _Mp4Sink(tmp, fps, exe, size)
        try:
            for k in idx:
                sink.add(frame(int(k)))
        finally:
            sink.close()
    return out_path


# ----------------------------------------------------------------- MuJoCo's 3D renderer


def render_3d(log: Any, out_path: str | Path, *, obstacles: Sequence[Any] = (), config: Any = None,
              sim: Any = None, fps: int = 20, width: int = 480, height: int = 360,
              speed: float = 1.0, max_frames: int | None = None, distance: float = 3.5,
              elevation: float = -30.0, azimuth: float = 20.0) -> Path:
    """The run replayed in MuJoCo's offscreen renderer: the logged pose and steering angles
    (and the wheel spin, integrated from the logged wheel speeds) set into a model built like
    the simulator's (same ``config``, ``sim``, ``obstacles``), a camera tracking the chassis
    from behind and to its right (``azimuth`` 0 looks along +x). About 0.1 s a frame at 480x360
    with EGL here (software rendering), ten times the 2D animation.

    Needs an offscreen OpenGL context, chosen by MuJoCo when it is first imported: start Python
    with ``MUJOCO_GL=egl`` (or ``osmesa``); without one this raises RuntimeError -- use
    :func:`render`, the 2D animation, which always works."""
    import mujoco

    from forceguide.sim import Platform

    out_path = Path(out_path)
    exe = _check_writer(out_path)
    backend = getattr(mujoco, "_MUJOCO_GL", None)
    try:
        from mujoco.rendering.classic import gl_context as _glc  # type: ignore

        backend = _glc._MUJOCO_GL
    except Exception:  # pragma: no cover - other MuJoCo layouts
        pass
    if backend not in ("egl", "osmesa"):
        raise RuntimeError("render_3d needs MuJoCo's offscreen renderer: set MUJOCO_GL=egl (or "
                           "osmesa) before Python imports mujoco, or use render() (2D)")
    t, pose = log_field(log, "t"), log_field(log, "pose")
    if t is None or pose is None or len(t) == 0:
        raise ValueError("the log has no samples (t and pose are needed)")
    n = len(t)
    steer = log_field(log, "steer_angle", np.zeros((n, 4)))
    wheel_speed = log_field(log, "wheel_speed", np.zeros((n, 4)))
    dt = float(t[1] - t[0]) if n > 1 else 1e-3
    spin = np.cumsum(wheel_speed, axis=0) * dt
    frame_times = np.arange(float(t[0]), float(t[-1]) + 1e-9, speed / fps)
    if max_frames is not None and len(frame_times) > max_frames:
        frame_times = frame_times[np.linspace(0, len(frame_times) - 1, int(max_frames)).round().astype(int)]
    idx = np.clip(np.searchsorted(t, frame_times - 1e-9), 0, n - 1)

    platform = Platform(config, sim, obstacles)
    m, d = platform.model, platform.data
    steer_q = [m.joint(f"steer{i}").qposadr[0] for i in range(4)]
    spin_q = [m.joint(f"spin{i}").qposadr[0] for i in range(4)]
    renderer = mujoco.Renderer(m, height, width)
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    camera.trackbodyid = platform.chassis_id
    camera.distance, camera.elevation, camera.azimuth = distance, elevation, azimuth

    def frame(k: int) -> np.ndarray:
        x, y, yaw = pose[k]
        d.qpos[0:3] = (x, y, platform.spec.wheel_radius)
        d.qpos[3:7] = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
        d.qpos[steer_q] = steer[k]
        d.qpos[spin_q] = spin[k]
        mujoco.mj_kinematics(m, d)
        renderer.update_scene(d, camera)
        rgb = renderer.render()
        return np.concatenate([rgb, np.full(rgb.shape[:2] + (1,), 255, np.uint8)], axis=2)

    out_path.parent.mkdir(parents=True, exist_ok=True)
    try:
        with atomic_path(out_path) as tmp:
            if exe is None:
                sink = _GifSink(tmp, int(fps), [frame(int(idx[0])), frame(int(idx[-1]))])
            else:
                sink = _Mp4Sink(tmp, int(fps), exe, (width, height))
            try:
                for k in idx:
                    sink.add(frame(int(k)))
            finally:
                sink.close()
    finally:
        renderer.close()
    return out_path


def render_for_run(log: Any, out_dir: Path, video: str | Path, **render_options: Any) -> tuple[Path, float]:
    """Render a scenario's animation: a bare file name goes into the run folder. Returns the
    path written and the seconds it took (for the summary)."""
    import time

    video = Path(video)
    if not video.is_absolute() and video.parent == Path("."):
        video = Path(out_dir) / video
    start = time.perf_counter()
    render(log, video, **render_options)
    return video, time.perf_counter() - start
