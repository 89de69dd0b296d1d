"""Costs and network utility: pure functions, plus a report that shows every term.

U = eta * R - alpha * exp(beta * delta) - zeta * K - per_kbyte * kB - per_kjoule * kJ
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from .scenario import Costs


def twin_cost(alpha: float, beta: float, delta: float) -> float:
    """Building a twin of noise variance delta: alpha e^{beta delta}, beta < 0."""
    return alpha * math.exp(beta * delta)


def physical_cost(zeta: float, k: int | float) -> float:
    return zeta * k


def traffic_cost(per_kbyte: float, nbytes: float) -> float:
    return per_kbyte * nbytes / 1000.0


def energy_cost(per_kjoule: float, joules: float) -> float:
    return per_kjoule * joules / 1000.0


@dataclass(frozen=True)
class CostReport:
    sum_rate: float
    """R: the average per-slot sum rate in the physical space, bit/s/Hz."""
    performance: float
    twin: float
    physical: float
    traffic: float
    energy: float
    traffic_bytes: float
    energy_j: float

    @property
    def utility(self) -> float:
        return self.performance - self.twin - self.physical - self.traffic - self.energy

    def as_dict(self) -> dict:
        return {**asdict(self), "utility": self.utility}

    def format(self) -> str:
        rows = [
            ("eta * R (performance)", self.performance),
            ("- twin  alpha e^(beta delta)", -self.twin),
            ("- physical  zeta K", -self.physical),
            (f"- traffic  ({self.traffic_bytes / 1000:.1f} kB)", -self.traffic),
            (f"- energy  ({self.energy_j / 1000:.2f} kJ)", -self.energy),
            ("= utility U", self.utility),
        ]
        return "\n".join(f"{name:<32}{value:>12.2f}" for name, value in rows)


def report(costs: Costs, sum_rate: float, k: int, delta: float, traffic_bytes: float = 0.0, energy_j: float = 0.0,
           m: int | None = None) -> CostReport:
    """With ``m`` (the fleet size) given, an all-physical fleet (k >= m) pays no twin cost:
    it has no virtual UAVs to generate (as in planner.utility)."""
    return CostReport(
        sum_rate=sum_rate,
        performance=costs.eta * sum_rate,
        twin=0.0 if m is not None and k >= m else twin_cost(costs.alpha, costs.beta, delta),
        physical=physical_cost(costs.zeta, k),
        traffic=traffic_cost(costs.per_kbyte, traffic_bytes),
        energy=energy_cost(costs.per_kjoule, energy_j),
        traffic_bytes=traffic_bytes,
        energy_j=energy_j,
    )
