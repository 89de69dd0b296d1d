"""Gymnasium registrations, as data: each id's single env and its vector entry point."""

import gymnasium as gym

ENVS = {"mavtwin/MixedFleet-v0": ("mavtwin.envs.mixed_fleet:MixedFleetEnv", "mavtwin.envs.vector:MixedFleetVectorEnv")}


def register() -> None:
    for env_id, (entry, vector_entry) in ENVS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry, vector_entry_point=vector_entry)
