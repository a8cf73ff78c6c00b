"""The arm executing a tracking run (report chapter 6, problems.md P5): an interactive pygame window
with UP (start) and RESTART buttons, pause and speed keys, and a headless GIF/MP4 export of the same
scene. The real arm is drawn in colour, the optimal reference arm in grey, to scale.

Buttons UP, RESTART, PAUSE, − and + (speed); keys: space pauses, ↑/↓ (or +/−) change the speed, u
starts, r restarts, q or Esc quits.
"""
from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

from flexarm.model.arm import TwoLinkArm  # noqa: E402
from flexarm.physics.params import ArmParams  # noqa: E402
from flexarm.sim.trace import Trace  # noqa: E402

COLORS = {"bg": (250, 250, 250), "grid": (225, 225, 225), "ref": (150, 150, 150), "link1": (31, 119, 180),
          "link2": (214, 39, 40), "joint": (20, 20, 20), "trail": (255, 170, 60), "text": (30, 30, 30),
          "button": (220, 230, 245), "button_on": (120, 170, 230), "pivot": (60, 60, 60)}
SPEEDS = (0.1, 0.25, 0.5, 1.0, 2.0, 4.0)
"""The playback speeds the window steps through (1.0: real time)."""


@dataclass
class Player:
    """Playback state, driven by events: UP starts, RESTART goes back to the initial (perturbed) state.

    Attributes
    ----------
    n_samples : samples of the trace;  dt : its sample time [s]
    index : the position in samples (fractional: playback advances by wall time)
    playing : whether it advances;  speed_level : index into ``SPEEDS``
    """

    n_samples: int
    dt: float
    index: float = 0.0
    playing: bool = False
    speed_level: int = 3  # SPEEDS[3] = real time

    @property
    def speed(self) -> float:
        """The playback speed (1.0: real time)."""
        return SPEEDS[self.speed_level]

    @property
    def sample(self) -> int:
        """The sample shown: ``index`` rounded down, at most the last."""
        return int(min(self.index, self.n_samples - 1))

    def up(self) -> None:
        """Start playing (from the beginning when at the end)."""
        if self.sample >= self.n_samples - 1:
            self.index = 0.0
        self.playing = True

    def restart(self) -> None:
        """Back to the first sample, paused."""
        self.index, self.playing = 0.0, False

    def toggle_pause(self) -> None:
        """Pause, or resume."""
        self.playing = not self.playing

    def faster(self, step: int) -> None:
        """Move ``step`` levels along ``SPEEDS`` (negative: slower), staying within it."""
        self.speed_level = int(np.clip(self.speed_level + step, 0, len(SPEEDS) - 1))

    def advance(self, seconds: float) -> None:
        """Move on by ``seconds`` of wall time at the current speed; stop at the end."""
        if self.playing:
            self.index = min(self.index + seconds * self.speed / self.dt, self.n_samples - 1)
            if self.index >= self.n_samples - 1:
                self.playing = False


class Scene:
    """Draws one frame of a trace onto a pygame Surface. Needs no display (headless export uses it).

    Parameters
    ----------
    trace : Trace
        The run; states after a divergence (non-finite) are not drawn.
    params : ArmParams
        The arm it ran on (link lengths set the scale).
    size : (width, height) [px]
    trail_seconds : float
        Length of the tip's trail [s of the run].
    buttons : bool
        Draw the window's buttons (not in an export).
    """

    def __init__(self, trace: Trace, params: ArmParams, size=(640, 480), trail_seconds: float = 1.5,
                 buttons: bool = True):
        import pygame

        pygame.font.init()
        self.pg = pygame
        self.trace, self.arm = trace, TwoLinkArm(params)
        self.size = size
        w, h = size
        reach = params.l1 + params.l2
        self.scale = 0.42 * min(w, h - 60) / reach
        self.origin = (w // 2, (h + 40) // 2)
        self.font = pygame.font.SysFont(None, 22)
        self.trail_samples = max(1, int(trail_seconds / (trace.time[1] - trace.time[0])))
        valid = np.all(np.isfinite(trace.xs), axis=1)
        self.xs = np.where(valid[:, None], trace.xs, np.nan)
        self.elbow, self.tip = self.arm.joint_positions(np.nan_to_num(self.xs))
        self.ref_elbow, self.ref_tip = self.arm.joint_positions(trace.xs_ref)
        self.valid = valid
        self.buttons = {}
        if buttons:
            self.buttons = {"UP": pygame.Rect(10, 10, 60, 30), "RESTART": pygame.Rect(78, 10, 90, 30),
                            "PAUSE": pygame.Rect(176, 10, 70, 30), "-": pygame.Rect(254, 10, 30, 30),
                            "+": pygame.Rect(290, 10, 30, 30)}

    def to_px(self, p) -> tuple[int, int]:
        """Pixel coordinates of the point p = (x, y) [m] (y up, the pivot at the origin)."""
        return int(self.origin[0] + self.scale * p[0]), int(self.origin[1] - self.scale * p[1])

    def _arm(self, surf, elbow, tip, c1, c2, width):
        pg = self.pg
        e, t = self.to_px(elbow), self.to_px(tip)
        pg.draw.line(surf, c1, self.origin, e, width)
        pg.draw.line(surf, c2, e, t, width)
        for p in (self.origin, e, t):
            pg.draw.circle(surf, COLORS["joint"], p, max(3, width // 2 + 1))

    def draw(self, surf, k: int, player: Player | None = None) -> None:
        """Draw sample k onto ``surf``: reach circle, reference arm (grey), tip trail, real arm, the time
        and error |x − x*|, and the buttons; a ``player`` adds its speed and pause state and lights the
        active button."""
        pg = self.pg
        surf.fill(COLORS["bg"])
        reach_px = int(self.scale * (self.arm.params.l1 + self.arm.params.l2))
        pg.draw.circle(surf, COLORS["grid"], self.origin, reach_px, 1)
        pg.draw.line(surf, COLORS["grid"], (self.origin[0] - reach_px, self.origin[1]),
                     (self.origin[0] + reach_px, self.origin[1]), 1)
        self._arm(surf, self.ref_elbow[k], self.ref_tip[k], COLORS["ref"], COLORS["ref"], 6)
        lo = max(0, k - self.trail_samples)
        pts = [self.to_px(p) for p, ok in zip(self.tip[lo:k + 1], self.valid[lo:k + 1]) if ok]
        if len(pts) > 1:
            pg.draw.lines(surf, COLORS["trail"], False, pts, 2)
        if self.valid[k]:
            self._arm(surf, self.elbow[k], self.tip[k], COLORS["link1"], COLORS["link2"], 8)
        pg.draw.rect(surf, COLORS["pivot"], (self.origin[0] - 12, self.origin[1] - 4, 24, 8))
        err = np.linalg.norm(self.trace.xs[k] - self.trace.xs_ref[k]) if self.valid[k] else np.inf
        lines = [f"t = {self.trace.time[k]:6.2f} s   |x - x*| = {err:.3f}",
                 f"{self.trace.controller} ({self.trace.solver})" + ("" if self.valid[k] else "   DIVERGED")]
        if player is not None:
            lines[1] += f"   speed {player.speed:g}x" + ("" if player.playing else "   paused")
        w = self.size[0]
        for i, text in enumerate(lines):
            img = self.font.render(text, True, COLORS["text"])
            surf.blit(img, (w - img.get_width() - 10, 10 + 20 * i))
        for name, rect in self.buttons.items():
            active = player is not None and ((name == "UP" and player.playing)
                                             or (name == "PAUSE" and not player.playing and player.index > 0))
            pg.draw.rect(surf, COLORS["button_on"] if active else COLORS["button"], rect, border_radius=5)
            pg.draw.rect(surf, COLORS["text"], rect, 1, border_radius=5)
            img = self.font.render(name, True, COLORS["text"])
            surf.blit(img, (rect.centerx - img.get_width() // 2, rect.centery - img.get_height() // 2))

    def frame(self, k: int) -> np.ndarray:
        """One frame as an (H, W, 3) uint8 array (for export)."""
        surf = self.pg.Surface(self.size)
        self.draw(surf, k)
        return np.transpose(self.pg.surfarray.array3d(surf), (1, 0, 2)).copy()


def handle_event(event, player: Player, scene: Scene) -> bool:
    """Apply one pygame event to the player; False when the window should close."""
    pg = scene.pg
    if event.type == pg.QUIT:
        return False
    if event.type == pg.MOUSEBUTTONDOWN and event.button == 1:
        clicks = {"UP": player.up, "RESTART": player.restart, "PAUSE": player.toggle_pause,
                  "-": lambda: player.faster(-1), "+": lambda: player.faster(1)}
        for name, rect in scene.buttons.items():
            if rect.collidepoint(event.pos):
                clicks[name]()
    elif event.type == pg.KEYDOWN:
        key = event.key
        if key in (pg.K_q, pg.K_ESCAPE):
            return False
        actions = {pg.K_SPACE: player.toggle_pause, pg.K_u: player.up, pg.K_r: player.restart,
                   pg.K_UP: lambda: player.faster(1), pg.K_PLUS: lambda: player.faster(1),
                   pg.K_EQUALS: lambda: player.faster(1), pg.K_DOWN: lambda: player.faster(-1),
                   pg.K_MINUS: lambda: player.faster(-1)}
        if key in actions:
            actions[key]()
    return True


OFFSCREEN_DRIVERS = ("dummy", "offscreen")
"""SDL video drivers that draw to memory only: a window there is seen by no one."""


def missing_display() -> str:
    """Why no window opened here could be seen, or '' when one can.

    SDL told to draw off screen (``SDL_VIDEODRIVER`` dummy or offscreen) has no display; on Linux and
    the BSDs with no driver named, neither does a session with DISPLAY (X11) and WAYLAND_DISPLAY unset,
    where SDL would fall back to drawing off screen. Elsewhere a desktop is assumed.
    """
    drivers = [d.strip().lower() for d in os.environ.get("SDL_VIDEODRIVER", "").split(",") if d.strip()]
    if drivers and all(d in OFFSCREEN_DRIVERS for d in drivers):
        return f"SDL_VIDEODRIVER={os.environ['SDL_VIDEODRIVER']} draws off screen"
    if (not drivers and sys.platform.startswith(("linux", "freebsd", "openbsd", "netbsd"))
            and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))):
        return "no display to open a window on (DISPLAY and WAYLAND_DISPLAY are unset)"
    return ""


def run_window(trace: Trace, params: ArmParams, size=(800, 600), fps: int = 60, max_frames: int | None = None,
               headless: bool = False) -> Player:
    """Open the interactive window and play ``trace`` until it is closed.

    Parameters
    ----------
    trace, params : the run and the arm it ran on
    size : (width, height) of the window [px]
    fps : frames drawn per second of wall time
    max_frames : stop after this many frames (tests), or None to run until closed
    headless : draw on SDL's off-screen driver, seen by no one (tests). Without it, a machine with no
        usable display (:func:`missing_display`) is refused at once instead of drawing to nowhere and
        waiting forever for a close that cannot come.

    Returns
    -------
    Player
        The playback state when the window closed.

    Raises
    ------
    ValueError
        If there is no usable display (and not ``headless``): the message says to use ``--save``.
    RuntimeError
        If SDL cannot open the window.
    """
    import pygame

    advice = "; use --save FILE.gif (or .mp4) to write the animation instead"
    reason = "" if headless else missing_display()
    if reason:
        raise ValueError(reason + advice)
    try:
        pygame.display.init()  # display and fonts only: no audio device is needed
        driver = pygame.display.get_driver()
        if not headless and driver in OFFSCREEN_DRIVERS:  # SDL fell back to drawing off screen
            pygame.quit()
            raise ValueError(f"no usable display (SDL chose its {driver!r} video driver){advice}")
        pygame.font.init()
        screen = pygame.display.set_mode(size)
    except pygame.error as exc:
        pygame.quit()
        raise RuntimeError(f"cannot open a window ({exc}){advice}") from None
    pygame.display.set_caption("flexarm: the arm executing a tracking run")
    scene = Scene(trace, params, size)
    player = Player(n_samples=len(trace.time), dt=float(trace.time[1] - trace.time[0]))
    clock = pygame.time.Clock()
    running, frames = True, 0
    try:
        while running and (max_frames is None or frames < max_frames):
            for event in pygame.event.get():
                running = handle_event(event, player, scene) and running
            player.advance(clock.tick(fps) / 1000.0)
            scene.draw(screen, player.sample, player)
            pygame.display.flip()
            frames += 1
    finally:
        pygame.quit()
    return player


def frame_plan(time, fps: float, realtime: float, gif: bool) -> tuple[np.ndarray, np.ndarray]:
    """The samples an export draws, and how long each frame is shown [ms].

    The frames together last the run's duration ``time[-1] - time[0]`` divided by ``realtime``: frame
    i shows the sample i frame intervals × realtime into the run, and the last frame shows the final
    sample for what remains of the duration (to within half an interval in an MP4, whose frames all
    last 1 / fps). A GIF's delays are whole centiseconds (Pillow truncates milliseconds: 1000 / 15 ms
    would play as 60 ms, 10 % fast), so its interval is the whole number of centiseconds nearest
    100 / fps, at least 2 (browsers play shorter delays as 10 cs).

    Parameters
    ----------
    time : (T,) sample times of the run [s], evenly spaced
    fps : frames per second asked for
    realtime : playback speed (2.0: twice as fast as the run)
    gif : round the delays to whole centiseconds

    Returns
    -------
    samples : (n,) int indices into ``time``
    durations : (n,) display time of each frame [ms] (whole centiseconds for a GIF)
    """
    dt = float(time[1] - time[0])
    interval = 10.0 * max(2, round(100.0 / fps)) if gif else 1000.0 / fps
    total = 1000.0 * float(time[-1] - time[0]) / realtime
    n = max(1, round(total / interval))
    samples = np.minimum(np.round(np.arange(n) * interval * realtime / (1000.0 * dt)), len(time) - 1).astype(int)
    samples[-1] = len(time) - 1
    durations = np.full(n, interval)
    durations[-1] = total - (n - 1) * interval
    if gif:
        durations[-1] = 10.0 * max(2, round(durations[-1] / 10.0))
    return samples, durations


def check_export(path, fps, realtime, flag: str = "") -> None:
    """Refuse (ValueError) an export :func:`export` cannot write: a path not ending in .gif or .mp4, a
    frame rate that is not a positive number (above 50 for a GIF, whose delays are whole centiseconds),
    a playback speed that is not finite and positive. ``flag``: how the caller names the settings
    ('--' for the command line's --fps, --realtime)."""
    if Path(path).suffix.lower() not in (".gif", ".mp4"):
        raise ValueError(f"{flag}save must end in .gif or .mp4, got {str(path)!r}")
    if fps is None or not fps > 0:
        raise ValueError(f"{flag}fps must be a positive number of frames per second, got {fps!r}")
    if not 0 < realtime < np.inf:
        raise ValueError(f"{flag}realtime must be a finite playback speed > 0, got {realtime!r}")
    if Path(path).suffix.lower() == ".gif" and fps > 50:
        raise ValueError(f"a GIF shows at most 50 frames per second (its delays are whole centiseconds), "
                         f"got {flag}fps {fps}")


def export(trace: Trace, params: ArmParams, path: str | Path, fps: int = 20, realtime: float = 1.0,
           size=(480, 360), progress=None) -> Path:
    """Write the scene to a GIF (Pillow) or MP4 (imageio-ffmpeg), with no display needed.

    ``realtime`` is the playback speed: 2.0 plays the run twice as fast; the file lasts the run's
    duration / realtime (:func:`frame_plan`; a GIF's frame rate is the nearest that whole-centisecond
    delays allow). Written atomically.
    """
    from flexarm._io import atomic_path

    path = Path(path)
    check_export(path, fps, realtime)
    suffix = path.suffix.lower()
    samples, durations = frame_plan(trace.time, fps, realtime, gif=suffix == ".gif")
    scene = Scene(trace, params, size, buttons=False)
    frames = []
    for i, k in enumerate(samples):
        frames.append(scene.frame(int(k)))
        if progress and i % 50 == 0:
            progress(i, len(samples))
    with atomic_path(path, suffix=suffix) as tmp:
        if suffix == ".gif":
            from PIL import Image

            imgs = [Image.fromarray(f).quantize(colors=64, method=Image.Quantize.MEDIANCUT) for f in frames]
            imgs[0].save(tmp, save_all=True, append_images=imgs[1:], duration=durations.astype(int).tolist(),
                         loop=0, optimize=True)
        else:
            try:
                import imageio.v2 as imageio
            except ImportError:
                raise ValueError("MP4 export needs imageio and imageio-ffmpeg: pip install 'flexarm[video]' (in a clone: pip install '.[video]')") from None
            with imageio.get_writer(tmp, fps=fps, codec="libx264", format="FFMPEG", macro_block_size=8) as writer:
                for f in frames:
                    writer.append_data(f)
    return path
