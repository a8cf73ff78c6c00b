"""The animation, headless: the window's buttons and keys, the drawn pixels, and the GIF/MP4 export."""
import os
import subprocess
import sys
import time as wall

os.environ["SDL_VIDEODRIVER"] = "dummy"
os.environ["SDL_AUDIODRIVER"] = "dummy"

import numpy as np
import pygame
import pytest

from flexarm.viz.animation import COLORS, Player, Scene, export, handle_event, missing_display, run_window
from flexarm.physics.params import ArmParams
from flexarm.sim.trace import Trace


def make_trace(T=400, dt=0.01):
    time = np.arange(T) * dt
    ref = np.zeros((T, 4))
    ref[:, 0] = np.linspace(0, np.pi, T)
    xs = ref.copy()
    xs[:, 0] += 0.6 * np.exp(-time)  # the real arm starts off the reference and converges to it
    xs[:, 1] -= 0.8 * np.exp(-time)
    return Trace(time=time, xs=xs, us=np.zeros((T, 1)), xs_ref=ref, us_ref=np.zeros((T, 1)),
                 solve_time=np.zeros(T - 1), controller="tvlqr", solver="riccati")


@pytest.fixture
def scene():
    pygame.init()
    yield Scene(make_trace(), ArmParams(), size=(640, 480))
    pygame.quit()


def click(scene, player, name):
    event = pygame.event.Event(pygame.MOUSEBUTTONDOWN, button=1, pos=scene.buttons[name].center)
    return handle_event(event, player, scene)


def test_up_starts_and_restart_returns_to_the_perturbed_start(scene):
    player = Player(n_samples=400, dt=0.01)
    assert not player.playing
    assert click(scene, player, "UP") and player.playing
    player.advance(1.0)
    assert player.sample == 100
    click(scene, player, "RESTART")
    assert player.sample == 0 and not player.playing
    player.advance(1.0)
    assert player.sample == 0  # paused: time does not move


def test_pause_and_speed_buttons(scene):
    player = Player(n_samples=400, dt=0.01)
    click(scene, player, "UP")
    click(scene, player, "PAUSE")
    assert not player.playing
    click(scene, player, "+")
    assert player.speed == 2.0
    click(scene, player, "PAUSE")
    player.advance(0.5)
    assert player.playing and player.sample == 100  # twice real time
    click(scene, player, "-"), click(scene, player, "-")
    assert player.speed == 0.5


def test_keys_pause_speed_and_quit(scene):
    player = Player(n_samples=400, dt=0.01)
    key = lambda k: handle_event(pygame.event.Event(pygame.KEYDOWN, key=k), player, scene)
    key(pygame.K_u)
    assert player.playing
    key(pygame.K_SPACE)
    assert not player.playing
    key(pygame.K_UP)
    assert player.speed == 2.0
    key(pygame.K_DOWN), key(pygame.K_DOWN)
    assert player.speed == 0.5
    assert key(pygame.K_q) is False


def _count(img, color, tol=30):
    return int(np.sum(np.all(np.abs(img.astype(int) - color) < tol, axis=-1)))


def test_frame_shows_both_arms(scene):
    first = scene.frame(0)
    assert first.shape == (480, 640, 3)
    assert _count(first, COLORS["link1"]) > 200 and _count(first, COLORS["link2"]) > 200
    assert _count(first, COLORS["ref"]) > 200  # at t = 0 the arms are apart: the grey one shows
    last = scene.frame(399)
    # At the end the real arm covers the reference: far less grey is visible.
    assert _count(last, COLORS["ref"]) < 0.5 * _count(first, COLORS["ref"])


def test_animate_command_exports_a_trace(tmp_path):
    from flexarm.app.cli import main

    make_trace().save(tmp_path / "trace.npz")
    assert main(["animate", "--trace", str(tmp_path / "trace.npz"), "--save", str(tmp_path / "a.gif"),
                 "--fps", "5"]) == 0
    assert (tmp_path / "a.gif").stat().st_size > 1000
    (tmp_path / "a.gif").write_bytes(b"mine")
    again = ["animate", "--trace", str(tmp_path / "trace.npz"), "--save", str(tmp_path / "a.gif"), "--fps", "5"]
    assert main(again) == 2 and (tmp_path / "a.gif").read_bytes() == b"mine"  # refused: no --force
    assert main(again + ["--force"]) == 0 and (tmp_path / "a.gif").stat().st_size > 1000
    assert main(["animate", "--trace", str(tmp_path / "missing.npz"), "--save", str(tmp_path / "new" / "b.gif"),
                 "--fps", "5"]) == 2 and not (tmp_path / "new").exists()
    assert main(["animate", "--trace", str(tmp_path / "missing.npz")]) == 2


def test_animate_exits_1_when_the_run_it_made_missed_its_goal(tmp_path):
    from flexarm.app.cli import main

    gif = tmp_path / "lost.gif"
    assert main(["animate", "--problem", "p1", "--delta", "3,3,20,20", "--save", str(gif), "--fps", "1"]) == 1
    assert gif.stat().st_size > 1000  # shown all the same


def test_window_runs_headless():
    player = run_window(make_trace(), ArmParams(), size=(320, 240), max_frames=5, headless=True)
    assert player.sample == 0 and not player.playing


@pytest.mark.parametrize("env, unusable", [
    ({"SDL_VIDEODRIVER": "dummy", "DISPLAY": ":0"}, True),
    ({"SDL_VIDEODRIVER": "offscreen"}, True),
    ({"SDL_VIDEODRIVER": "x11", "DISPLAY": ":0"}, False),
    ({"SDL_VIDEODRIVER": "kmsdrm"}, False),  # a console framebuffer needs no X11 or Wayland
    ({"DISPLAY": ":0"}, False),
    ({"WAYLAND_DISPLAY": "wayland-0"}, False),
    ({}, True),
])
def test_which_displays_are_usable(monkeypatch, env, unusable):
    monkeypatch.setattr(sys, "platform", "linux")
    for name in ("SDL_VIDEODRIVER", "DISPLAY", "WAYLAND_DISPLAY"):
        monkeypatch.delenv(name, raising=False)
    for name, value in env.items():
        monkeypatch.setenv(name, value)
    assert bool(missing_display()) is unusable


def test_a_window_with_no_display_is_refused_not_drawn_to_nowhere():
    # SDL_VIDEODRIVER=dummy (set above) and no headless: nobody could see or close the window.
    with pytest.raises(ValueError, match="use --save"):
        run_window(make_trace(), ArmParams(), size=(320, 240), max_frames=5)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="DISPLAY tells of a display on Linux only")
def test_animate_without_a_display_says_save_within_seconds(tmp_path):
    make_trace().save(tmp_path / "trace.npz")
    env = {k: v for k, v in os.environ.items() if k not in ("SDL_VIDEODRIVER", "DISPLAY", "WAYLAND_DISPLAY")}
    t0 = wall.perf_counter()
    done = subprocess.run([sys.executable, "-m", "flexarm.app.cli", "animate", "--trace", str(tmp_path / "trace.npz")],
                          env=env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and wall.perf_counter() - t0 < 30
    assert done.stderr.startswith("flexarm: error:") and "--save" in done.stderr and done.stderr.count("\n") == 1


@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
def test_export(tmp_path, suffix):
    if suffix == ".mp4":
        pytest.importorskip("imageio_ffmpeg", reason="MP4 export needs imageio-ffmpeg (flexarm[video])")
    path = export(make_trace(), ArmParams(), tmp_path / f"run{suffix}", fps=10, realtime=2.0, size=(160, 120))
    assert path.exists() and path.stat().st_size > 1000
    if suffix == ".gif":
        from PIL import Image

        with Image.open(path) as im:
            assert im.n_frames == 20  # 3.99 s at 2× real time, 10 frames/s; the last shows the final sample
    with pytest.raises(ValueError, match="must end in .gif or .mp4"):
        export(make_trace(), ArmParams(), tmp_path / "run.avi")


def gif_duration_ms(path) -> int:
    from PIL import Image

    with Image.open(path) as im:
        total = 0
        for i in range(im.n_frames):
            im.seek(i)
            total += im.info["duration"]
    return total


@pytest.mark.parametrize("samples, dt, fps, realtime", [
    (20000, 1e-3, 15, 1.0),  # the report's: 1000 / 15 ms per frame played as 60 ms, 10 % fast
    (400, 0.01, 10, 2.0),    # a whole frame too many: 5 % slow
    (400, 0.01, 7, 0.5),     # slow motion
])
def test_a_gif_lasts_the_run_divided_by_the_playback_speed(tmp_path, samples, dt, fps, realtime):
    trace = make_trace(samples, dt)
    path = export(trace, ArmParams(), tmp_path / "run.gif", fps=fps, realtime=realtime, size=(80, 60))
    want = 1000 * (trace.time[-1] - trace.time[0]) / realtime
    assert gif_duration_ms(path) == pytest.approx(want, rel=0.01)
