"""Offscreen pictures of a run: the twin from above, the obstacle, the contact force, the controller's mode.

``render_scenario`` runs a scenario's closed loop (the same loop as ``parasafe run``:
``sim.runner.ClosedLoop.run``, with a per-cycle callback that draws the frames) and
writes an .mp4 (imageio-ffmpeg) or a .gif (pillow) in slow motion. Rendering is
headless: MuJoCo's ``Renderer`` on an EGL context, or OSMesa if EGL does not work
(``MUJOCO_GL`` picks the first one to try; unset: egl).

What a frame shows (top camera "top" of sim.builder):
- the robot, the obstacle (with a translucent halo: at video sizes it is a few pixels),
- red arrows: the contact forces the obstacle exerts on the robot, at the contact points,
- a cyan arrow at the platform: the observer's estimate of the external force on the
  platform coordinates (F_hat, x and y),
- a small disc at the desired platform position x_d (it jumps when a reaction starts),
- text: scenario, time, slow-motion factor, the controller's mode, contact force, |F_hat|.
"""

from __future__ import annotations

import importlib
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ParasafeError

if TYPE_CHECKING:  # Pillow is imported where a GIF is written
    from PIL.Image import Image as PilImage

FORCE_SCALE = 0.004  # m of arrow per N (50 N -> 0.2 m)
MIN_ARROW_FORCE = 0.5  # N: smaller forces draw no arrow
ARROW_WIDTH = 0.012  # m
ARROW_Z = 0.06  # m, just above every robot geom (the platform disc ends at 0.04 m)
CONTACT_RGBA = np.array([0.85, 0.05, 0.05, 1.0], np.float32)
OBSERVER_RGBA = np.array([0.0, 0.65, 0.8, 0.85], np.float32)
HALO_RGBA = np.array([1.0, 0.75, 0.1, 0.35], np.float32)
TARGET_RGBA = np.array([0.15, 0.15, 0.15, 0.8], np.float32)
MODE_COLORS = {"task": (46, 125, 50), "reaction": (230, 110, 0), "zero_g": (120, 60, 190)}
SAFE_COLOR = (200, 30, 30)
VIDEO_SUFFIXES = (".mp4", ".gif")
SUPERSAMPLE = 2  # render at 2x and average 2x2 pixel blocks
WINDOW_BEFORE_CONTACT = 0.3  # s: default window starts this long before the planned first contact
WINDOW_AFTER_CONTACT = 0.7  # s: ... and ends at least this long after it,
WINDOW_TRAVEL = 0.1  # m: ... or once the task would have moved this far at its peak speed (slow clampings)


class RenderError(ParasafeError):
    """Rendering is impossible here (no OpenGL backend), or a request that cannot be drawn."""


# ---------------------------------------------------------------- OpenGL backend
_GL_BACKENDS = ("egl", "osmesa")
_gl_backend: str | None = None


def prepare_gl_env() -> None:
    """Before ``mujoco`` is first imported: make ``MUJOCO_GL`` name a backend that can load.

    Unset: egl. A backend whose library is missing (``import mujoco`` itself fails with
    ``MUJOCO_GL=osmesa`` and no libOSMesa) is replaced by the other headless one. After
    ``mujoco`` is imported this does nothing; ``ensure_gl`` still picks a working context.
    """
    if "mujoco" in sys.modules:
        return
    requested = os.environ.get("MUJOCO_GL", "").strip().lower()
    if requested in ("glfw", "glx") and _has_display():
        return
    if requested not in _GL_BACKENDS:
        requested = "egl"
    import ctypes.util

    libs = {"egl": "EGL", "osmesa": "OSMesa"}
    if ctypes.util.find_library(libs[requested]) is None:
        other = next(b for b in _GL_BACKENDS if b != requested)
        if ctypes.util.find_library(libs[other]) is not None:
            requested = other
    os.environ["MUJOCO_GL"] = requested


def _has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")) or sys.platform == "darwin"


def ensure_gl() -> str:
    """Pick a headless OpenGL backend for mujoco.Renderer and return its name.

    MuJoCo chooses its context class when ``mujoco`` is first imported, from ``MUJOCO_GL``
    (unset: GLFW, which needs a display). Here the backend named by ``MUJOCO_GL`` (egl or
    osmesa; default egl) is tried first, the other one next; the first that creates a
    context is installed for ``mujoco.Renderer``. ``MUJOCO_GL=glfw|glx`` is respected as is.
    """
    global _gl_backend
    if _gl_backend is not None:
        return _gl_backend
    requested = os.environ.get("MUJOCO_GL", "").strip().lower()
    if requested in ("glfw", "glx") and _has_display():
        _gl_backend = requested
        return requested
    order = [requested] if requested in _GL_BACKENDS else []
    order += [b for b in _GL_BACKENDS if b not in order]
    errors = []
    for backend in order:
        try:
            cls = _context_class(backend)
            ctx = cls(16, 16)
            ctx.make_current()
            ctx.free()
        except Exception as exc:  # noqa: BLE001 - any failure means: try the next backend
            errors.append(f"{backend}: {type(exc).__name__}: {str(exc).strip() or 'failed'}")
            _forget_opengl(backend)
            continue
        _install_context_class(cls)
        os.environ["MUJOCO_GL"] = backend
        _gl_backend = backend
        return backend
    raise RenderError(
        "no headless OpenGL for rendering (" + "; ".join(errors) + "). Install EGL "
        "(libegl1 libgl1-mesa-dri) or OSMesa (libosmesa6), or run with MUJOCO_GL=glfw on a display"
    )


def _context_class(backend: str):
    return importlib.import_module(f"mujoco.{backend}").GLContext


def _forget_opengl(backend: str) -> None:
    """Undo a failed backend import so the next one can load PyOpenGL for its own platform."""
    if os.environ.get("PYOPENGL_PLATFORM", "").lower() == backend:
        os.environ.pop("PYOPENGL_PLATFORM")
    for name in list(sys.modules):
        if name == "OpenGL" or name.startswith("OpenGL.") or name.startswith(f"mujoco.{backend}"):
            sys.modules.pop(name, None)


def _install_context_class(cls) -> None:
    import mujoco
    from mujoco.rendering.classic import gl_context

    gl_context.GLContext = cls  # read by mujoco.Renderer when it creates its context
    mujoco.GLContext = cls


# ---------------------------------------------------------------- frames
@dataclass
class FrameState:
    """What a frame writes besides the scene: the controller's view of the cycle."""

    mode: str = "task"
    F_hat: np.ndarray | None = None
    x_d: np.ndarray | None = None


class FrameRenderer:
    """Draws frames of a twin: MuJoCo's scene from the top camera, force arrows, text.

    ``speed`` is only written on the frame (the slow-motion factor).
    """

    def __init__(
        self,
        twin,
        width: int = 640,
        height: int = 480,
        camera: str = "top",
        title: str = "",
        speed: float | None = None,
    ):
        ensure_gl()
        import mujoco

        self._mj = mujoco
        m = twin.model
        for name, v, limit in (("width", width, m.vis.global_.offwidth), ("height", height, m.vis.global_.offheight)):
            if not (isinstance(v, (int, np.integer)) and 16 <= v <= limit):
                raise RenderError(f"render {name} must be an integer in [16, {limit}] pixels, got {v!r}")
        try:
            m.camera(camera)
        except KeyError:
            raise RenderError(f"the twin has no camera named {camera!r}") from None
        self.width, self.height, self.camera, self.title, self.speed = int(width), int(height), camera, title, speed
        # Antialiasing by 2x supersampling without MSAA when the offscreen buffer allows it:
        # on a software renderer (llvmpipe) that is 2-3x faster than MuJoCo's 4x MSAA.
        self.supersample = (
            SUPERSAMPLE
            if (SUPERSAMPLE * width <= m.vis.global_.offwidth and SUPERSAMPLE * height <= m.vis.global_.offheight)
            else 1
        )
        samples = m.vis.quality.offsamples
        if self.supersample > 1:
            m.vis.quality.offsamples = 0  # read once, when the renderer's GL context is made
        try:
            self.renderer = mujoco.Renderer(m, self.height * self.supersample, self.width * self.supersample)
        except mujoco.FatalError as exc:
            raise RenderError(
                f"could not create an OpenGL context for rendering (MUJOCO_GL={os.environ.get('MUJOCO_GL', '')}): {exc}"
            ) from None
        finally:
            m.vis.quality.offsamples = samples
        self._obstacle_bodies = [m.body(f"obstacle{j}").id for j in range(len(twin.obstacles))]
        self._obstacle_radius = [ob.radius for ob in twin.obstacles]
        self._platform = m.body("platform").id
        self._font, self._font_small = _fonts(self.height)

    def close(self) -> None:
        self.renderer.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def frame(self, twin, state: FrameState) -> np.ndarray:
        """(height, width, 3) uint8 image of the twin's current state."""
        mj = self._mj
        r = self.renderer
        r.update_scene(twin.data, camera=self.camera)
        scn = r.scene
        d = twin.data
        for body, radius in zip(self._obstacle_bodies, self._obstacle_radius):
            p = d.xpos[body]
            self._add(scn, mj.mjtGeom.mjGEOM_CYLINDER, [radius + 0.03, 0.002, 0], [p[0], p[1], -0.06], HALO_RGBA)
        reading = twin.contact() if (twin.obstacles and d.ncon) else None
        if reading is not None:
            for pt, f in zip(reading.points, reading.forces):
                self._arrow(scn, pt, -f, CONTACT_RGBA)  # f is on the obstacle: draw the one on the robot
        if state.F_hat is not None:
            self._arrow(scn, d.xpos[self._platform][:2], state.F_hat[:2], OBSERVER_RGBA)
        if state.x_d is not None:
            self._add(
                scn, mj.mjtGeom.mjGEOM_CYLINDER, [0.012, 0.002, 0], [state.x_d[0], state.x_d[1], 0.05], TARGET_RGBA
            )
        img = r.render()
        k = self.supersample
        if k > 1:
            img = img.reshape(self.height, k, self.width, k, 3).mean(axis=(1, 3), dtype=np.float32)
            img = (img + 0.5).astype(np.uint8)
        f_c = reading.max_force if reading is not None else 0.0
        return self._text(img, twin.time, state, f_c)

    # -------------------------------------------------------------- scene helpers
    def _add(self, scn, geom_type, size, pos, rgba):
        if scn.ngeom >= scn.maxgeom:
            return None
        g = scn.geoms[scn.ngeom]
        self._mj.mjv_initGeom(g, geom_type, np.asarray(size, float), np.asarray(pos, float), np.eye(3).ravel(), rgba)
        g.category = self._mj.mjtCatBit.mjCAT_DECOR
        scn.ngeom += 1
        return g

    def _arrow(self, scn, at, force, rgba):
        force = np.asarray(force, float)
        if np.linalg.norm(force) < MIN_ARROW_FORCE:
            return
        g = self._add(scn, self._mj.mjtGeom.mjGEOM_ARROW, [0, 0, 0], [0, 0, 0], rgba)
        if g is None:
            return
        a = np.array([at[0], at[1], ARROW_Z])
        b = a + FORCE_SCALE * np.array([force[0], force[1], 0.0])
        self._mj.mjv_connector(g, self._mj.mjtGeom.mjGEOM_ARROW, ARROW_WIDTH, a, b)

    # -------------------------------------------------------------- text
    def _text(self, img: np.ndarray, t: float, state: FrameState, f_c: float) -> np.ndarray:
        from PIL import Image, ImageDraw

        im = Image.fromarray(img)
        draw = ImageDraw.Draw(im, "RGBA")
        font, small = self._font, self._font_small
        pad = max(3, self.height // 80)
        line = _line_height(font)
        head = self.title + (f"  |  speed x{self.speed:g}" if self.speed else "")
        lines = [(head, (30, 30, 30), small)] if head.strip() else []
        lines.append((f"t = {t:6.3f} s", (30, 30, 30), font))
        F = 0.0 if state.F_hat is None else float(np.linalg.norm(state.F_hat[:2]))
        rows = [f"contact force {f_c:5.1f} N", f"observer |F|  {F:5.1f} N"]
        # a translucent white panel keeps the text readable where it overlaps the robot
        box_w = max(draw.textlength(tx, font=fn) for tx, _, fn in lines + [(r_, None, font) for r_ in rows])
        box_h = sum(_line_height(fn) for _, _, fn in lines) + 3 * line + 2
        draw.rectangle([0, 0, 2 * pad + box_w, 2 * pad + box_h], fill=(255, 255, 255, 170))
        y = pad
        for text, color, fnt in lines:
            draw.text((pad, y), text, fill=color, font=fnt)
            y += _line_height(fnt)
        mode = state.mode or "-"
        color = MODE_COLORS.get(mode, SAFE_COLOR if mode.startswith("safe") else (90, 90, 90))
        label = f" {mode.upper().replace('_', '-')} "
        w = draw.textlength(label, font=font)
        draw.rectangle([pad, y + 1, pad + w, y + line], fill=color + (235,))
        draw.text((pad, y + 1), label, fill=(255, 255, 255), font=font)
        y += line + 2
        draw.text((pad, y), rows[0], fill=(170, 10, 10), font=font)
        y += line
        draw.text((pad, y), rows[1], fill=(0, 110, 140), font=font)
        legend = "red: contact force on the robot   cyan: observer estimate   dot: x_d"
        draw.text((pad, self.height - pad - _line_height(small)), legend, fill=(70, 70, 70), font=small)
        return np.asarray(im)


def _fonts(height: int):
    from PIL import ImageFont

    size = max(10, height // 26)
    try:
        return ImageFont.load_default(size=size), ImageFont.load_default(size=max(9, int(size * 0.75)))
    except (TypeError, OSError):  # pillow without FreeType: the fixed bitmap font
        f = ImageFont.load_default()
        return f, f


def _line_height(font) -> int:
    box = font.getbbox("Ag")
    return int(box[3] - box[1] + max(2, (box[3] - box[1]) // 3))


# ---------------------------------------------------------------- video files
class VideoWriter:
    """Frames to .mp4 (H.264 via imageio-ffmpeg, streamed) or .gif (pillow, written on close)."""

    def __init__(self, path: str | Path, fps: float, width: int, height: int):
        self.path = Path(path)
        self.suffix = self.path.suffix.lower()
        if self.suffix not in VIDEO_SUFFIXES:
            raise RenderError(f"output file must end in .mp4 or .gif, got {str(path)!r}")
        if not (np.isfinite(fps) and 1 <= fps <= 100):
            raise RenderError(f"fps must be in [1, 100], got {fps!r}")
        self.fps = float(fps)
        self.n = 0
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if self.suffix == ".mp4":
            if width % 2 or height % 2:
                raise RenderError(f"an .mp4 needs an even width and height (H.264, yuv420p), got {width}x{height}")
            import imageio.v2 as imageio

            self._writer = imageio.get_writer(
                self.path,
                format="FFMPEG",
                mode="I",
                fps=self.fps,
                codec="libx264",
                pixelformat="yuv420p",
                quality=7,
                macro_block_size=1,
                ffmpeg_log_level="error",
            )
        else:
            self._frames: list[PilImage] = []  # a GIF's frames, quantised

    def append(self, frame: np.ndarray) -> None:
        if self.suffix == ".mp4":
            self._writer.append_data(frame)
        else:
            from PIL import Image

            self._frames.append(
                Image.fromarray(frame).quantize(colors=256, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
            )
        self.n += 1

    def abort(self) -> None:
        """Stop without leaving a partial file."""
        if self.suffix == ".mp4":
            try:
                self._writer.close()
            except Exception:  # noqa: BLE001 - the file is removed anyway
                pass
        self._frames = []
        self.path.unlink(missing_ok=True)

    def close(self) -> None:
        if self.suffix == ".mp4":
            self._writer.close()
            return
        if not self._frames:
            raise RenderError("no frames to write")
        duration_ms = int(round(1000.0 / self.fps / 10.0)) * 10  # GIF delays are in 1/100 s
        self._frames[0].save(
            self.path,
            save_all=True,
            append_images=self._frames[1:],
            duration=max(20, duration_ms),
            loop=0,
            disposal=1,
            optimize=False,
        )
        self._frames = []


# ---------------------------------------------------------------- a scenario as a video
@dataclass
class RenderResult:
    path: Path
    frames: int
    t_start: float
    t_end: float
    wall_s: float  # total wall time (simulation + rendering + encoding)
    render_s: float  # wall time spent drawing frames

    @property
    def frames_per_s(self) -> float:
        return self.frames / self.render_s if self.render_s > 0 else float("nan")


def default_window(scenario, planned_contact_s: float | None) -> tuple[float, float]:
    """(t_start, t_end): around the planned first contact, or the whole run without one.

    From 0.3 s before the contact to max(0.7 s, 0.1 m / task speed) after it: a slow
    clamping squeezes for a while before the observer sees it (0.05 m/s: 2 s).
    """
    if planned_contact_s is None or not np.isfinite(planned_contact_s):
        return 0.0, float(scenario.duration)
    t0 = max(0.0, planned_contact_s - WINDOW_BEFORE_CONTACT)
    after = max(WINDOW_AFTER_CONTACT, WINDOW_TRAVEL / float(scenario.motion.speed))
    return t0, min(float(scenario.duration), planned_contact_s + after)


def render_scenario(
    scenario,
    out_path: str | Path,
    fps: float = 50.0,
    speed: float = 0.25,
    width: int = 640,
    height: int = 480,
    t_start: float | None = None,
    t_end: float | None = None,
    model_dir=None,
    progress=None,
) -> RenderResult:
    """Run ``scenario`` (a Scenario, a file or a shipped name) and write a video of [t_start, t_end].

    ``speed`` is the slow-motion factor (0.25: a second of the run lasts 4 s of video); frames
    are taken every ``speed / fps`` s of simulated time, at cycle boundaries (1 ms). Default
    window: see ``default_window`` (around the planned first contact), or the whole run.
    ``progress(done, total)`` is called after each frame.
    """
    prepare_gl_env()
    from ..experiments.build import build
    from ..experiments.logs import scenario_logging
    from ..experiments.scenario import Scenario, load_scenario

    wall0 = time.perf_counter()
    if Path(out_path).suffix.lower() not in VIDEO_SUFFIXES:  # fail before a second of simulation
        raise RenderError(f"output file must end in .mp4 or .gif, got {str(out_path)!r}")
    if not (np.isfinite(fps) and 1 <= fps <= 100):
        raise RenderError(f"fps must be in [1, 100], got {fps!r}")
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    if not (np.isfinite(speed) and 0 < speed <= 10):
        raise RenderError(f"speed (slow-motion factor) must be in (0, 10], got {speed!r}")
    setup = build(scenario, model_dir=model_dir)
    twin, controller = setup.twin, setup.controller
    dt = twin.control_dt
    frame_dt = speed / fps
    if frame_dt < dt - 1e-12:
        raise RenderError(
            f"speed / fps = {frame_dt * 1e3:.3g} ms is shorter than the control cycle "
            f"({dt * 1e3:g} ms): lower the fps or raise the speed"
        )
    w0, w1 = default_window(scenario, None if setup.planned is None else setup.planned.time_s)
    t_start = w0 if t_start is None else float(t_start)
    t_end = w1 if t_end is None else float(t_end)
    if not (np.isfinite(t_start) and np.isfinite(t_end) and 0 <= t_start < t_end <= 600):
        raise RenderError(f"the window must satisfy 0 <= t_start < t_end <= 600 s, got [{t_start!r}, {t_end!r}]")
    n_frames = int(np.floor((t_end - t_start) / frame_dt + 1e-9)) + 1
    writer = VideoWriter(out_path, fps, width, height)
    render_s = 0.0
    next_k = 0
    ok = False
    try:
        with FrameRenderer(twin, width, height, title=scenario.name, speed=speed) as fr:

            def shoot(state: FrameState):
                nonlocal render_s, next_k
                t0 = time.perf_counter()
                writer.append(fr.frame(twin, state))
                render_s += time.perf_counter() - t0
                next_k += 1
                if progress is not None:
                    progress(next_k, n_frames)

            def due() -> bool:
                return next_k < n_frames and twin.time >= t_start + next_k * frame_dt - 0.5 * dt

            if due():  # t_start = 0: the frame before the first cycle
                shoot(FrameState("task", np.zeros(3), controller.cycle.x_d))

            def on_step(k, tw, cmd):
                while due():
                    shoot(FrameState(cmd.mode, cmd.F_hat, cmd.x_d))

            with scenario_logging(scenario.name):
                setup.run(t_end + 0.5 * dt, on_step=on_step)
        if writer.n == 0:
            raise RenderError("no frame fell in the window")
        writer.close()
        ok = True
    finally:
        if not ok:
            writer.abort()
    return RenderResult(Path(out_path), writer.n, t_start, t_end, time.perf_counter() - wall0, render_s)
