"""``make_sb3_vec_env(num_envs, ...)``: a Stable-Baselines3 ``VecEnv`` over the batched worlds.

So ``DQN("MlpPolicy", make_sb3_vec_env(128, physical=2, backend="ideal"))`` steps 128 worlds
in one call, where SB3's ``DummyVecEnv`` would loop over 128 single envs. It needs the
``sb3`` extra (stable-baselines3).

It adapts ``MixedFleetVectorEnv`` (same kwargs, same worlds) to SB3's conventions, as
``DummyVecEnv`` does for single envs: ``reset()`` returns the observations alone and uses
the seeds ``seed()`` stored (world i: seed + i) once; ``step`` returns ``dones`` (an episode
end is a truncation, so ``info["TimeLimit.truncated"]`` is True there) and a list of per-world
info dicts, each with ``sum_rate`` (the slot's noiseless sum rate) and, at an episode end, ``terminal_observation``. Rewards are float32, as
``DummyVecEnv`` gives them. ``get_attr``, ``set_attr`` and ``env_method`` reach the one
(unwrapped) vector env, and return its answer once per index asked.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import VecEnv

from mavtwin.envs.vector import MixedFleetVectorEnv


class MixedFleetSB3VecEnv(VecEnv):
    def __init__(self, env: gym.vector.VectorEnv) -> None:
        """``env``: a ``MixedFleetVectorEnv``, or one under Gymnasium's vector wrappers."""
        self.env = env
        super().__init__(env.num_envs, env.single_observation_space, env.single_action_space)
        self.metadata = env.metadata
        self._actions: np.ndarray | None = None

    def reset(self):
        seeds = None if all(s is None for s in self._seeds) else self._seeds
        obs, _ = self.env.reset(seed=seeds)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        obs, rewards, terminated, truncated, infos = self.env.step(self._actions)
        dones = terminated | truncated
        sum_rate = infos["sum_rate"]
        if dones.any():  # the finished slot's, as a single env's step info has it (not the restart's)
            sum_rate = np.where(dones, infos["final_info"]["sum_rate"], sum_rate)
        out = [{"sum_rate": float(s), "TimeLimit.truncated": bool(t and not d)} for s, t, d in zip(sum_rate, truncated, terminated)]
        if dones.any():
            for i in np.flatnonzero(dones):
                out[i]["terminal_observation"] = infos["final_obs"][i]
                if "lost" in infos:
                    out[i]["lost"] = infos["lost"][i]
        return obs, rewards.astype(np.float32), dones, out

    def close(self) -> None:
        self.env.close()

    def _count(self, indices) -> int:
        return len(list(self._get_indices(indices)))

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(self.env.unwrapped, attr_name)] * self._count(indices)

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        setattr(self.env.unwrapped, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        return [getattr(self.env.unwrapped, method_name)(*method_args, **method_kwargs)] * self._count(indices)

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False] * self._count(indices)


def make_sb3_vec_env(num_envs: int = 128, **kwargs: Any) -> MixedFleetSB3VecEnv:
    """An SB3 ``VecEnv`` of ``num_envs`` batched worlds; ``kwargs`` as ``MixedFleetVectorEnv``'s."""
    return MixedFleetSB3VecEnv(MixedFleetVectorEnv(num_envs, **kwargs))
