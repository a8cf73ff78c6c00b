"""``import flexarm.envs`` registers flexarm's Gymnasium environments (gymnasium, the ``[rl]`` extra):

* ``flexarm/Pendubot-v0``: the suite's pendubot (preset ``dp-c1.1``);
* ``flexarm/Acrobot-v0``: the suite's acrobot (preset ``dp-acrobot-c1.1``).

``gymnasium.make(id, **kwargs)`` builds :class:`flexarm.interop.envs.ArmEnv` (10 s episodes: 5000 steps of
2 ms), ``gymnasium.make_vec(id, num_envs=N, **kwargs)`` :class:`flexarm.interop.envs.ArmVectorEnv`; any
keyword of theirs (``preset``, ``reward``, ``randomization``, ...) passes through. Without the import,
``gymnasium.make("flexarm.envs:flexarm/Pendubot-v0")`` imports it.
"""
import gymnasium

IDS = {"flexarm/Pendubot-v0": {"arm": "pendubot", "preset": "dp-c1.1"},
       "flexarm/Acrobot-v0": {"arm": "acrobot", "preset": "dp-acrobot-c1.1"}}
"""Each id's keywords."""
EPISODE_STEPS = 5000
"""An episode: the boards' 10 s at 2 ms."""

for _id, _kwargs in IDS.items():
    if _id not in gymnasium.registry:
        gymnasium.register(_id, entry_point="flexarm.interop.envs:ArmEnv",
                           vector_entry_point="flexarm.interop.envs:ArmVectorEnv",
                           max_episode_steps=EPISODE_STEPS, kwargs=_kwargs)

__all__ = ["IDS", "EPISODE_STEPS"]
