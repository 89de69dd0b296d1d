"""A PettingZoo loop over the mixed fleet: each UAV an agent, all acting at once.

Each UAV flies toward its slot of the static placement (the fly-to-placement heuristic, in
the agents' own terms: an agent sees itself first, then the others), and earns its own
marginal gain (``credit="marginal"``). The per-agent returns and the fleet's noiseless sum
are printed per episode. Swap ``policy`` for your MAPPO or QMIX agents.

    .venv/bin/python docs/examples/pettingzoo_loop.py --episodes 2
"""

import argparse

import numpy as np

from mavtwin.envs.parallel import parallel_env
from mavtwin.model.baselines import FlyToPlacement, heading_toward


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=2, help="episodes to fly (default 2)")
    p.add_argument("--physical", type=int, default=2, help="physical UAVs, in-process here (default 2)")
    p.add_argument("--seed", type=int, default=0, help="seed of the twin's noise (default 0)")
    args = p.parse_args()

    env = parallel_env(physical=args.physical, delta=0.8, credit="marginal", backend="ideal")
    targets = FlyToPlacement(env.sc).targets  # (M, 2) metres: each UAV's slot of the placement
    size = np.array(env.sc.size_m)

    def policy(agent: str, obs: np.ndarray) -> int:
        j = env.possible_agents.index(agent)
        return int(heading_toward(obs[:2] * size, targets[j]))  # its own position comes first

    for episode in range(args.episodes):
        obs, infos = env.reset(seed=args.seed if episode == 0 else None)
        returns, fleet = dict.fromkeys(env.agents, 0.0), 0.0
        while env.agents:
            obs, rewards, terminations, truncations, infos = env.step({a: policy(a, obs[a]) for a in env.agents})
            for a, r in rewards.items():
                returns[a] += r
            fleet += infos["uav_0"]["sum_rate"]
        print(f"episode {episode}: " + ", ".join(f"{a} {r:.1f}" for a, r in returns.items()) + f"; fleet sum rate {fleet:.1f}")
    env.close()


if __name__ == "__main__":
    main()
