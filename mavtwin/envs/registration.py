"""Gymnasium registrations, as data."""

import gymnasium as gym

ENVS = {"mavtwin/MixedFleet-v0": "mavtwin.envs.mixed_fleet:MixedFleetEnv"}


def register() -> None:
    for env_id, entry in ENVS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry)
