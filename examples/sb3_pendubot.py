"""Train a small stable-baselines3 agent in flexarm's pendubot env and score it on the boards.

Needs the ``[rl]`` extra (``pip install '.[rl]'``). ``python examples/sb3_pendubot.py [STEPS]`` trains SAC
for STEPS env steps (4000 by default: a demonstration, not a champion), saves it to ``pendubot_sac.zip``
(or ``$FLEXARM_SB3_MODEL``) and prints its performance v2 row. The saved policy is then a controller like
any other, from this file:

    flexarm benchmark performance-v2 --controller examples/sb3_pendubot.py:policy --out rows/sac

where ``policy`` loads the saved model and scales the board's measured state as the env observes it.
"""
import os
import sys

import gymnasium as gym
import numpy as np

import flexarm.envs  # noqa: F401  (registers flexarm/Pendubot-v0)
from flexarm.interop.envs import PolicyController

MODEL = os.environ.get("FLEXARM_SB3_MODEL", "pendubot_sac.zip")


def train(steps: int = 4000, path: str = MODEL, seed: int = 0):
    """SAC with a small network on the pendubot, 1 s episodes from hanging at rest; saved to ``path``."""
    from stable_baselines3 import SAC

    env = gym.make("flexarm/Pendubot-v0", max_episode_steps=500)
    model = SAC("MlpPolicy", env, policy_kwargs={"net_arch": [64, 64]}, learning_starts=500, seed=seed, verbose=0)
    model.learn(total_timesteps=steps)
    model.save(path)
    return model


def policy(path: str = MODEL) -> PolicyController:
    """The saved agent as a board controller (the factory ``--controller`` calls)."""
    from stable_baselines3 import SAC

    model = SAC.load(path, device="cpu")

    def predict(obs):
        return model.predict(obs, deterministic=True)[0]

    predict.name = "sac"
    return PolicyController(predict, preset="dp-c1.1")


if __name__ == "__main__":
    from flexarm.benchmark import score

    train(int(sys.argv[1]) if len(sys.argv) > 1 else 4000)
    row = score("performance-v2", policy())
    print(f"performance v2 of {row['controller']}: {row['score']:.4f}",
          {k: round(float(v), 4) for k, v in row["criteria"].items() if np.isscalar(v)})
