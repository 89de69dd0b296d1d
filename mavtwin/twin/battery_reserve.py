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
