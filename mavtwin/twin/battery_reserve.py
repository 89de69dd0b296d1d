"""The energy a physical UAV must keep to come home: from the area's farthest corner to the
hangar at the scenario's speed, then down from the flight height, on the airframe's power
model, times a safety factor. Pure."""

from __future__ import annotations

from mavtwin.link.energy_estimate import PowerModel, model_power_w
from mavtwin.model.scenario import Scenario

DESCENT_MPS = 0.5
"""ArduCopter's LAND_SPEED (50 cm/s), the slower of the two autopilots' final descents."""
FACTOR = 1.5
"""Margin over the model: wind, a detour, a pack that sags."""


def home_reserve_j(sc: Scenario, power: PowerModel = PowerModel(), factor: float = FACTOR) -> float:
    far = sc.far_corner_m
    cruise = model_power_w(power, True, (sc.uavs.speed_mps, 0.0, 0.0)) * far / sc.uavs.speed_mps
    descent = model_power_w(power, True, (0.0, 0.0, DESCENT_MPS)) * sc.uavs.height_m / DESCENT_MPS
    return factor * (cruise + descent)


def episode_model_j(sc: Scenario, power: PowerModel = PowerModel()) -> float:
    """An episode's energy on the power model, all of it at cruise speed: the need before any
    episode has been measured."""
    return model_power_w(power, True, (sc.uavs.speed_mps, 0.0, 0.0)) * sc.episode.slots * sc.episode.tau_s


def swaps_due(left_j: list[float], episode_j: list[float], reserve_j: float) -> list[int]:
    """The vehicles, over home between episodes, whose pack cannot fly one more episode and
    still keep the reserve. An unknown charge (NaN: no capacity or share reported) is never
    due: preflight says no-go for such a pack, and the twin cannot judge it."""
    return [i for i, (left, need) in enumerate(zip(left_j, episode_j)) if left == left and left < need + reserve_j]
