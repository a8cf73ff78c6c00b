"""flexarm's Gymnasium environments against gymnasium's own Acrobot-v1, in one run, all through
gymnasium.make / make_vec (their wrappers included): steps per second of one env, and env-steps per
second of the vector env's 1024 copies (one compiled kernel call a step). Each is the best of a few
repeats (the machine is noisy).

Run: pip install -e '.[rl]' && python bench/bench_env.py
"""
import time

import gymnasium as gym
import numpy as np

import flexarm.envs  # noqa: F401  (registers the ids)


def single_rate(env_id: str, action, steps: int = 20000, repeats: int = 3) -> float:
    env = gym.make(env_id)
    env.reset(seed=0)
    best = 0.0
    for _ in range(repeats):
        t = time.perf_counter()
        for _ in range(steps):
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
        best = max(best, steps / (time.perf_counter() - t))
    return best


def vector_rate(env_id: str, num_envs: int = 1024, steps: int = 2000, repeats: int = 3) -> float:
    env = gym.make_vec(env_id, num_envs=num_envs)
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-1, 1, (steps, num_envs, 1)).astype(np.float32)
    env.step(actions[0])
    best = 0.0
    for _ in range(repeats):
        t = time.perf_counter()
        for a in actions:
            env.step(a)
        best = max(best, steps * num_envs / (time.perf_counter() - t))
    return best


def main():
    gym.make("flexarm/Pendubot-v0").reset(seed=0)  # load the compiled kernels
    acrobot = single_rate("Acrobot-v1", 1)
    ours = {k: single_rate(f"flexarm/{k}-v0", np.array([0.3], np.float32)) for k in ("Pendubot", "Acrobot")}
    vec = vector_rate("flexarm/Pendubot-v0")
    print(f"gymnasium Acrobot-v1, one env:        {acrobot:12,.0f} steps/s")
    for k, v in ours.items():
        print(f"flexarm/{k}-v0, one env: {v:12,.0f} steps/s   {v / acrobot:6.1f}x Acrobot-v1 (target >= 3x)")
    print(f"flexarm/Pendubot-v0, 1024 copies:     {vec:12,.0f} env-steps/s {vec / acrobot:6.0f}x Acrobot-v1 "
          "(target >= 100x)")


if __name__ == "__main__":
    main()
