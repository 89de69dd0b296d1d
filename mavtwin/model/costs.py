"""Costs and network utility: the one formula, pure, for numpy and torch alike.

U = eta R - [K < M] alpha e^{beta delta} - zeta K - per_kbyte kB - per_kjoule kJ

- R: the physical-space average sum rate per slot.
- An all-physical fleet (K = M) needs no twin, so it pays no twin cost. A relaxed K (G
  trains on a real-valued K) pays min(1, M - K) of it, which is continuous.
- kB and kJ: the sync traffic and battery energy of the physical flying during training,
  priced per physical UAV-slot. A transition with K physical UAVs stands for K UAV-slots of
  real flight, whichever of the batched worlds it came from, so the cost measured on the
  MAVLink worlds is scaled by (physical UAV-slots in all the training data) / (UAV-slots
  flown on MAVLink): ``priced``. The assumption: every world's physical UAVs would fly, talk
  and spend as the measured ones did, bring-up and homing included.
"""

from __future__ import annotations

from dataclasses import astuple, dataclass, replace

import numpy as np

from mavtwin.errors import ConfigError

NAMES = ("eta", "alpha", "beta", "zeta", "per_kbyte", "per_kjoule")


@dataclass(frozen=True)
class Weights:
    """The six cost weights, in NAMES order (a scenario's ``[costs]``)."""

    eta: float
    """Weight of the physical-space average sum rate R."""
    alpha: float
    """Twin cost scale: alpha e^(beta delta)."""
    beta: float
    """Twin cost exponent, < 0: a noisier twin is cheaper."""
    zeta: float
    """Cost per physical UAV."""
    per_kbyte: float
    """Cost per kB of measured sync traffic."""
    per_kjoule: float
    """Cost per kJ of measured battery energy."""

    def __post_init__(self) -> None:
        if not self.beta < 0:
            raise ConfigError(f"beta must be < 0 (a noisier twin is cheaper), got {self.beta}")
        for n in NAMES:
            v = getattr(self, n)
            if n != "beta" and not (v >= 0 and np.isfinite(v)):
                raise ConfigError(f"cost weight {n} must be a finite number >= 0, got {v}")

    @classmethod
    def of(cls, costs, **overrides) -> Weights:
        """From a scenario's ``Costs``, with overrides."""
        return replace(cls(*(getattr(costs, n) for n in NAMES)), **overrides)

    def array(self) -> np.ndarray:
        return np.array(astuple(self), dtype=float)


@dataclass(frozen=True)
class MeasuredCosts:
    """What one physical UAV-slot cost on MAVLink, and the training budget a plan prices."""

    kbyte_per_uav_slot: float
    """Sync traffic per physical UAV-slot, kB (measured)."""
    kjoule_per_uav_slot: float
    """Battery energy per physical UAV-slot, kJ (measured)."""
    transitions: int
    """The training budget each planned run is priced over: K UAV-slots per transition."""
    measured_uav_slots: int = 0
    """The UAV-slots the figures were measured over."""

    def __post_init__(self) -> None:
        for n in ("kbyte_per_uav_slot", "kjoule_per_uav_slot", "transitions"):
            v = getattr(self, n)
            if not (np.isfinite(v) and v >= 0):
                raise ConfigError(f"MeasuredCosts.{n} must be a finite number >= 0, got {v}")

    @property
    def kbyte_per_uav(self) -> float:
        """Priced traffic of one physical UAV over one training run, kB."""
        return self.kbyte_per_uav_slot * self.transitions

    @property
    def kjoule_per_uav(self) -> float:
        """Priced energy of one physical UAV over one training run, kJ."""
        return self.kjoule_per_uav_slot * self.transitions


def priced(measured: float, measured_uav_slots: int, uav_slots: int) -> float:
    """A cost measured over ``measured_uav_slots`` extrapolated to ``uav_slots`` at the same rate."""
    if measured_uav_slots <= 0:
        raise ConfigError(f"priced: nothing was measured (measured_uav_slots = {measured_uav_slots})")
    return measured * uav_slots / measured_uav_slots


def _lib(*xs):
    """torch when any argument is a tensor (G takes gradients through U), else numpy."""
    if any(type(x).__module__.split(".")[0] == "torch" for x in xs):
        import torch

        return torch
    return np


def terms(w, perf, k, delta, kbytes, kjoules, m: int) -> tuple:
    """(performance, twin, physical, traffic, energy): U is the first minus the others.
    ``w``: (..., 6) weights in NAMES order, array or tensor; the rest broadcast."""
    lib = _lib(w, perf, k, delta)
    eta, alpha, beta, zeta, wkb, wkj = (w[..., i] for i in range(6))
    if lib is np:
        has_twin = np.clip(m - np.asarray(k, dtype=float), 0.0, 1.0)
    else:
        has_twin = lib.clamp(lib.as_tensor(m - k, dtype=lib.float64), 0.0, 1.0)
    return eta * perf, has_twin * alpha * lib.exp(beta * delta), zeta * k, wkb * kbytes, wkj * kjoules


def utility(w, perf, k, delta, kbytes, kjoules, m: int):
    p, twin, phys, traffic, energy = terms(w, perf, k, delta, kbytes, kjoules, m)
    return p - twin - phys - traffic - energy


def planned_utility(w, perf, k, delta, mc: MeasuredCosts, m: int):
    """U of training with K physical UAVs over ``mc.transitions``, priced per UAV-slot."""
    return utility(w, perf, k, delta, mc.kbyte_per_uav * k, mc.kjoule_per_uav * k, m)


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
    """The priced traffic (the measured one where nothing needs extrapolating)."""
    energy_j: float
    measured_traffic_bytes: float | None = None
    """What the MAVLink worlds really exchanged, over ``measured_uav_slots``."""
    measured_energy_j: float | None = None
    measured_uav_slots: int | None = None
    priced_uav_slots: int | None = None

    @property
    def utility(self) -> float:
        return self.performance - self.twin - self.physical - self.traffic - self.energy

    def as_dict(self) -> dict:
        from dataclasses import asdict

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
        out = "\n".join(f"{name:<32}{value:>12.2f}" for name, value in rows)
        if self.measured_uav_slots:
            out += (f"\npriced over {self.priced_uav_slots} physical UAV-slots from "
                    f"{self.measured_traffic_bytes / 1000:.1f} kB and {self.measured_energy_j / 1000:.2f} kJ "
                    f"measured over {self.measured_uav_slots} on MAVLink")
        return out


def report(costs, sum_rate: float, k: int, delta: float, m: int, traffic_bytes: float = 0.0, energy_j: float = 0.0,
           measured: dict | None = None) -> CostReport:
    """Every term of U for one run: a scenario's ``Costs``, R, K of M, δ and the priced costs.
    ``measured`` (traffic_bytes, energy_j, uav_slots, priced_uav_slots) says where they came from."""
    w = Weights.of(costs).array()
    p, twin, phys, traffic, energy = terms(w, sum_rate, k, delta, traffic_bytes / 1000.0, energy_j / 1000.0, m)
    src = {}
    if measured:
        src = {"measured_traffic_bytes": float(measured["traffic_bytes"]), "measured_energy_j": float(measured["energy_j"]),
               "measured_uav_slots": int(measured["uav_slots"]), "priced_uav_slots": int(measured["priced_uav_slots"])}
    return CostReport(float(sum_rate), float(p), float(twin), float(phys), float(traffic), float(energy),
                      float(traffic_bytes), float(energy_j), **src)
