"""``mavtwin.envs.parallel.parallel_env(...)``: the mixed fleet as a PettingZoo parallel env.

Each UAV is an agent, ``uav_0`` .. ``uav_{M-1}``, and all of them act at once each slot.
For the multi-agent libraries (MAPPO and QMIX implementations, RLlib's multi-agent API,
BenchMARL) that speak PettingZoo. It needs the ``pettingzoo`` extra.

- **Action**: ``Discrete(4)`` per agent, the UAV's heading (0 north, 1 east, 2 south, 3 west).
- **Observation**: ``Box(0, 1, (2M,), float32)`` per agent: the whole fleet's positions
  divided by the area's size, the agent's own (x, y) first and then the others' in index
  order. So one shared policy can serve every UAV (parameter sharing), and each UAV still
  sees where the rest of the fleet is, as the single env's agent does.
- **State**: ``state()`` is the fleet's positions in index order, ``state_space`` the
  single env's observation space: the global state a centralised critic (MAPPO, QMIX) takes.
- **Reward**: with ``credit="shared"`` (the default) every agent gets the fleet's reward, the
  twin's sum rate for the slot. With ``credit="marginal"`` (per-pair noise only) each gets
  its own marginal gain, the sum rate less what it would be without that UAV, as the
  trainer's marginal credit has it.
- **Episode end**: every agent is truncated at the scenario's last slot (or when a physical
  vehicle is lost, with ``info["lost"]``); ``agents`` is then empty until ``reset()``.
  Never terminated.
- **Infos** per agent: ``sum_rate`` (the noiseless fleet sum), ``uav_rate`` (that UAV's
  own), ``slot``, ``traffic_bytes`` and ``energy_j`` (the MAVLink vehicles'); a reset's have
  no rates (no slot flown yet).
- **Seeds and physical UAVs** as in the single env: ``reset(seed=s)`` gives exactly the
  transitions of ``MixedFleetEnv`` reset with ``seed=s`` under the same headings; UAVs
  0..K-1 are physical (``vehicles``/``clock``, ``launch=True``, or ``backend="ideal"``).
  ``reset`` takes ``options`` and reads none of them.

An unknown agent name, a live agent without an action, or a heading outside 0..3 raises
``ValueError`` naming what was expected, before the fleet moves.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from pettingzoo import ParallelEnv

from mavtwin.envs.episode import OneWorld
from mavtwin.envs.fleet_options import scenario_of
from mavtwin.errors import ConfigError
from mavtwin.model import motion
from mavtwin.model.scenario import Scenario


class MixedFleetParallelEnv(ParallelEnv):
    metadata = {"name": "mavtwin_mixed_fleet_v0", "render_modes": [], "is_parallelizable": True}

    def __init__(self, scenario: str | Scenario = "paper", physical: int = 0, delta: float | None = None,
                 noise_model: str | None = None, credit: str = "shared", vehicles: list[str] | None = None, clock: str | None = None,
                 launch: bool = False, physical_space: bool = False, backend: str = "mavlink", log_dir: str | None = None,
                 signing_key_file: str | None = None, render_mode: str | None = None) -> None:
        self.sc = scenario_of(scenario)
        m = self.sc.uavs.count
        self.episode = OneWorld(self.sc, physical=physical, delta=delta, noise_model=noise_model, credit=credit,
                                vehicles=vehicles, clock=clock, launch=launch, physical_space=physical_space, backend=backend,
                                log_dir=log_dir, signing_key_file=signing_key_file)
        self.worlds = self.episode.worlds
        self.credit, self.physical, self.render_mode = credit, self.worlds.physical, render_mode
        self.possible_agents = [f"uav_{j}" for j in range(m)]
        self.agents: list[str] = []
        self._index = {a: j for j, a in enumerate(self.possible_agents)}
        # each agent's view: its own position first, then the others' in index order
        self._order = np.array([[j, *(i for i in range(m) if i != j)] for j in range(m)])
        self.state_space = gym.spaces.Box(0.0, 1.0, (2 * m,), np.float32)
        self.observation_spaces = {a: gym.spaces.Box(0.0, 1.0, (2 * m,), np.float32) for a in self.possible_agents}
        self.action_spaces = {a: gym.spaces.Discrete(motion.HEADINGS) for a in self.possible_agents}
        self._rng = np.random.default_rng()

    def observation_space(self, agent: str) -> gym.spaces.Box:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> gym.spaces.Discrete:
        return self.action_spaces[agent]

    @property
    def fleet(self):
        """The physical UAVs (None on the ideal backend or with K = 0)."""
        return self.worlds.uavs

    def state(self) -> np.ndarray:
        return self.worlds.observe()[0]

    def _observations(self) -> dict[str, np.ndarray]:
        pos = self.worlds.observe()[0].reshape(-1, 2)
        return {a: pos[self._order[j]].ravel() for j, a in enumerate(self.possible_agents)}

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self.episode.reset(seed, self._rng)
        self.agents = list(self.possible_agents)
        return self._observations(), self._infos(None)

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        slot = self.episode.step(self._headings(actions))
        out = slot.out
        if out is None:  # a lost vehicle: nothing moved, the episode ends here
            return self._end(self._observations(), dict.fromkeys(self.agents, 0.0), self._infos(None))
        m = self.sc.uavs.count
        if self.credit == "marginal":
            rewards = {a: float(out.marginal[0, j]) for j, a in enumerate(self.possible_agents)}
        else:
            rewards = dict.fromkeys(self.possible_agents, float(out.reward[0]))
        pos = (out.final_obs[0]).reshape(m, 2)
        obs = {a: pos[self._order[j]].ravel() for j, a in enumerate(self.possible_agents)}
        infos = self._infos(out)
        if not slot.truncated:
            return obs, rewards, dict.fromkeys(self.agents, False), dict.fromkeys(self.agents, False), infos
        for info in infos.values():
            info.update(slot.episode_end)
        return self._end(obs, rewards, infos)

    def _end(self, obs, rewards, infos) -> tuple[dict, dict, dict, dict, dict]:
        """Every agent truncated; none left until reset()."""
        done = dict.fromkeys(self.agents, True)
        self.agents = []
        return obs, rewards, dict.fromkeys(done, False), done, infos

    def _headings(self, actions: dict[str, Any]) -> np.ndarray:
        if not isinstance(actions, dict):
            raise ConfigError(f"actions must be a dict {{agent: heading}} over {self.agents}, got {type(actions).__name__}")
        unknown = [a for a in actions if a not in self._index]
        if unknown:
            raise ConfigError(f"unknown agent(s) {unknown}: the agents are {self.possible_agents}")
        if not self.agents:
            raise RuntimeError("no live agents: the episode has ended; call reset()")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ConfigError(f"every live agent needs a heading; missing {missing}")
        h = np.zeros((1, len(self.possible_agents)), dtype=np.int64)
        for a, v in actions.items():
            if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)) and not (
                    isinstance(v, np.ndarray) and v.shape == () and np.issubdtype(v.dtype, np.integer)) or not 0 <= int(v) < motion.HEADINGS:
                raise ConfigError(f"{a}: a heading is an integer in 0..3 (0 north, 1 east, 2 south, 3 west), got {v!r}")
            h[0, self._index[a]] = int(v)
        return h

    def _infos(self, out) -> dict[str, dict]:
        """Per agent; before any slot is flown (a reset, a lost vehicle) there is no rate to give
        (no NaN either: PettingZoo's seed test compares infos for equality)."""
        traffic, energy = self.worlds.totals()
        lost = self.episode.lost
        common = {"slot": self.episode.slot_index(out), "traffic_bytes": traffic, "energy_j": energy,
                  **({"lost": lost} if lost is not None else {})}
        if out is None:
            return {a: dict(common) for a in self.possible_agents}
        return {a: {**common, "sum_rate": float(out.sum_rate[0]), "uav_rate": float(out.per_uav[0, j])}
                for j, a in enumerate(self.possible_agents)}

    def render(self) -> None:
        return None

    def close(self) -> None:
        self.episode.close()


def parallel_env(**kwargs: Any) -> MixedFleetParallelEnv:
    """The PettingZoo entry point, by the convention of its environment modules."""
    return MixedFleetParallelEnv(**kwargs)
