"""Score your own controller on flexarm's boards of the double_pendulum suite.

A controller is any object with ``reset()`` and ``tau = c(t, x)``: t [s], x = [q1, q2, q̇1, q̇2] (q1 from
hanging down, q2 relative to link 1), tau [N m] on the actuated joint, as the suite calls its controllers.
This one is flexarm's TV-LQR baseline fed a low-pass filtered velocity: a change a user might try
against the velocity-noise criterion. Run: ``python examples/own_controller.py``.
"""
import numpy as np

from flexarm.benchmark import make_controller, score


class FilteredBaseline:
    """The baseline with q̇ smoothed by v ← v + α (q̇ − v) before it reaches the feedback."""

    def __init__(self, alpha: float = 0.5):
        self.inner, self.alpha, self.v = make_controller("tvlqr-baseline", preset="dp-c1.1"), alpha, None

    def reset(self):
        self.inner.reset()
        self.v = None

    def __call__(self, t, x):
        x = np.array(x, dtype=float)
        self.v = x[2:] if self.v is None else self.v + self.alpha * (x[2:] - self.v)
        x[2:] = self.v
        return self.inner(t, x)


if __name__ == "__main__":
    controller = FilteredBaseline()
    for board, grid in (("performance-v2", None), ("global", None), ("robustness-v2", (7, 3, 10))):
        row = score(board, controller, grid=grid)
        criteria = ", ".join(f"{k} {v:.3g}" for k, v in row["criteria"].items())
        print(f"{board}: score {row['score']:.3f} ({criteria}; {row['wall_time_s']:.1f} s)")
