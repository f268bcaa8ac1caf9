"""Pictures of a run: offscreen frames (GIF, MP4) and the live viewer's loop, headless.

Rendering runs on EGL (or OSMesa): viz.render picks the backend itself, whatever
MUJOCO_GL was when mujoco was imported.
"""

from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

from parasafe.cli import app

SCENARIO = "platform_collision_0.25"  # strategy retraction: no classifier needed
W, H = 320, 240
FRAME_S = 0.02  # 50 frames/s at x1


@pytest.fixture(scope="module")
def window():
    """(t_start, t_end) of 6 frames: frame 3 at the run's peak contact force (its arrow: 4 mm per
    N, viz.render.FORCE_SCALE), frame 0 three frames (60 ms) before it, before the contact."""
    from parasafe.experiments.run import run

    res = run(SCENARIO)
    f = res.log["f_contact"].max(axis=1)
    peak = round(float(res.log["t"][int(np.argmax(f))]), 3)
    assert res.metrics.contact_start_s > peak - 3 * FRAME_S and f.max() > 15.0
    return peak - 3 * FRAME_S, peak + 2 * FRAME_S + 0.005, float(f.max())


def _frames_gif(path) -> np.ndarray:
    import imageio.v3 as iio

    return np.asarray(iio.imread(path, index=None))[..., :3]


def _frames_mp4(path) -> np.ndarray:
    import imageio.v2 as imageio

    with imageio.get_reader(path, format="FFMPEG") as r:
        return np.stack([f for f in r])


def _robot_colours(frame: np.ndarray) -> dict:
    """Pixels of each chain's colour (orange, blue, green links of sim.builder)."""
    R, G, B = (frame[..., i].astype(int) for i in range(3))
    return {
        "orange": int(((R > 150) & (G > 50) & (G < 130) & (B < 70)).sum()),
        "blue": int(((B > 140) & (R < 80) & (G < 150)).sum()),
        "green": int(((G > 110) & (R < 90) & (B < 100)).sum()),
    }


def _arrow_pixels(frame: np.ndarray) -> int:
    """Red contact-arrow pixels around the obstacle (above the platform, centre of the picture). Red,
    not orange: green and blue alike (the arrow's shades, e.g. RGB 195, 29, 26), where chain 3's
    orange link in shadow has green far above blue (160, 55, 5) and sits in the same window."""
    R, G, B = (frame[..., i].astype(int) for i in range(3))
    h, w = R.shape
    red = (R > 150) & (G < 60) & (B < 60) & (np.abs(G - B) < 25)
    return int(red[int(0.1 * h) : int(0.55 * h), int(0.4 * w) : int(0.6 * w)].sum())


def _check_frames(frames: np.ndarray, n: int, peak_force: float, colour_share: float = 0.5):
    h = frames.shape[1]
    assert frames.shape[0] == n and frames.shape[3] == 3
    for f in frames:
        assert f.std() > 20, "blank frame"
        assert min(_robot_colours(f).values()) > 200, _robot_colours(f)
    # frame k at t_start + k * 20 ms: frame 0 before the contact, frame 3 at its peak force, whose
    # arrow is FORCE_SCALE m per N long; the top camera sees 1.6 m over the picture's height
    from parasafe.viz.render import FORCE_SCALE

    arrow_px = peak_force * FORCE_SCALE * h / 1.6
    before, during = frames[0], frames[3]
    assert _arrow_pixels(before) < 10  # none, but for H.264's chroma bleeding at edges
    # at least half the arrow's length as a one-pixel line; H.264's 4:2:0 colour sampling keeps the
    # colour of one pixel in four (colour_share 0.25)
    assert _arrow_pixels(during) > max(colour_share * arrow_px, 2 * _arrow_pixels(before) + 5)
    assert np.abs(before.astype(int) - during.astype(int)).mean() > 0.5


@pytest.fixture(scope="module")
def gif(tmp_path_factory, window):
    out = tmp_path_factory.mktemp("render") / "run.gif"
    res = CliRunner().invoke(
        app,
        [
            "render",
            SCENARIO,
            "--out",
            str(out),
            "--fps",
            "50",
            "--slowmo",
            "1",
            "--width",
            str(W),
            "--height",
            str(H),
            "--start",
            str(window[0]),
            "--end",
            str(window[1]),
        ],
    )
    assert res.exit_code == 0, res.output
    assert "6 frames" in res.output
    return out, window[2]


def test_render_gif_from_the_command_line(gif):
    frames = _frames_gif(gif[0])
    assert frames.shape == (6, H, W, 3)
    _check_frames(frames, 6, gif[1])


def test_render_mp4(tmp_path, window):
    from parasafe.viz.render import render_scenario

    # the default size (640 x 480): H.264's 4:2:0 colour sampling leaves too few colour pixels of a
    # short arrow at 320 x 240
    out = tmp_path / "run.mp4"
    res = render_scenario(SCENARIO, out, fps=50, speed=1.0, t_start=window[0], t_end=window[1])
    assert res.frames == 6 and out.stat().st_size > 1000
    frames = _frames_mp4(out)
    assert frames.shape == (6, 480, 640, 3)
    _check_frames(frames, 6, window[2], colour_share=0.25)


def test_render_rejects_bad_requests(tmp_path):
    from parasafe.viz.render import RenderError, render_scenario

    with pytest.raises(RenderError, match=r"\.mp4 or \.gif"):
        render_scenario(SCENARIO, tmp_path / "run.avi")
    with pytest.raises(RenderError, match="control cycle"):
        render_scenario(SCENARIO, tmp_path / "run.gif", fps=100, speed=0.05)
    res = CliRunner().invoke(app, ["render", SCENARIO, "--out", str(tmp_path / "x.webm")])
    assert res.exit_code == 2
    assert "mp4 or .gif" in res.output and "Traceback" not in res.output
    assert not (tmp_path / "x.webm").exists()


def test_missing_opengl_is_one_clear_error(monkeypatch):
    import parasafe.viz.render as render

    def no_gl(backend):
        raise RuntimeError(f"cannot create an {backend} context")

    monkeypatch.setattr(render, "_gl_backend", None)
    monkeypatch.setattr(render, "_context_class", no_gl)
    monkeypatch.setattr(render, "_forget_opengl", lambda backend: None)
    monkeypatch.setenv("MUJOCO_GL", "egl")
    with pytest.raises(render.RenderError, match="no headless OpenGL.*egl.*osmesa"):
        render.ensure_gl()


def test_a_run_calls_on_step_after_every_cycle():
    from parasafe.experiments.build import build
    from parasafe.experiments.scenario import load_scenario

    setup = build(load_scenario(SCENARIO))
    twin = setup.twin
    seen = []
    log = setup.run(0.02, on_step=lambda k, tw, cmd: seen.append((k, tw.time, cmd.mode))).log
    assert [k for k, _, _ in seen] == list(range(20))
    assert np.allclose([t for _, t, _ in seen], log["t"] + twin.control_dt)
    assert {m for _, _, m in seen} == {"task"}


def test_view_without_display_is_one_line_exit_2():
    res = CliRunner().invoke(app, ["view", SCENARIO], env={"DISPLAY": None, "WAYLAND_DISPLAY": None})
    assert res.exit_code == 2
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and "display" in lines[0].lower(), res.output
    assert "Traceback" not in res.output


def test_a_viewer_push_reaches_the_physics_and_is_detected():
    """What the passive viewer's sync() does for a mouse push (mjv_applyPerturbForce into
    data.xfrc_applied), on the live loop that `parasafe view` steps: detection, the brake back, then
    at rest (the push still on) the retrace of the task's path (a retraction along F^ is not
    trusted right after the brake)."""
    import mujoco

    from parasafe.viz.viewer import LiveRun

    messages = []
    live = LiveRun(SCENARIO, report=messages.append)
    m, d = live.twin.model, live.twin.data
    live.advance(0.3, max_cycles=10_000)  # well before the planned contact (0.877 s)
    assert live.mode == "task" and live.controller.events.detection_s is None
    platform = m.body("platform").id
    pert = mujoco.MjvPerturb()
    pert.select, pert.active = platform, int(mujoco.mjtPertBit.mjPERT_TRANSLATE)
    pert.localpos[:] = 0.0
    pert.localmass = 0.642
    pert.refselpos[:] = d.xpos[platform] + np.array([0.1, 0.0, 0.0])  # dragged 10 cm along +x
    x0 = live.twin.true_x()
    pulls = []
    for _ in range(10):  # ten viewer frames
        d.xfrc_applied[:] = 0.0
        mujoco.mjv_applyPerturbForce(m, d, pert)
        pulls.append(d.xfrc_applied[platform, 0])
        live.advance(live.twin.time + 1 / 60)
    # the drag's spring pulls along +x (it weakens as the robot retracts towards the drag point)
    assert pulls[0] > 5.0 and min(pulls) > 0.0
    ev = live.controller.events
    assert ev.detection_s is not None and 0.3 < ev.detection_s < 0.4
    assert live.mode == "reaction" and ev.reaction == "brake_back->retrace"
    task = live.controller.planner.task  # backs out along the task's path, d_react = 5 cm (or to its start)
    on_path = min(np.linalg.norm(task.at(t)[0] - ev.target) for t in np.linspace(task.start_time, ev.detection_s, 2000))
    assert on_path < 1e-3 and np.linalg.norm(ev.target[:2] - x0[:2]) > 0.0
    assert any("detected" in s for s in messages) and any("task -> reaction" in s for s in messages)
    assert live.status()[1].splitlines()[2] == "reaction"
    # the viewer's Reset (mj_resetData) restarts the scenario at its start pose
    mujoco.mj_resetData(m, d)
    assert live.advance(1.0) == 0 and live.restarted
    assert live.mode == "task" and np.allclose(live.twin.true_x(), live.scenario.start, atol=1e-9)
