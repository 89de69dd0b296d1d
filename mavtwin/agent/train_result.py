"""What a training run returns and writes: ``TrainResult``, and result.json's record of the
costs (measured, priced) and the twin's calibration."""

from __future__ import annotations

from dataclasses import dataclass, field

from mavtwin.agent.config import DQNConfig
from mavtwin.agent.qnet import QNet
from mavtwin.envs.worlds import MixedWorlds
from mavtwin.model.costs import priced


@dataclass
class TrainResult:
    qnet: QNet
    physical_return: float
    """Greedy policy's noiseless return over one episode: its per-slot objective summed (the
    sum rate's, under the paper's reward)."""
    bound_return: float | None
    """episode.slots x the static-placement bound of the space it is judged in (the true
    world's where physical UAVs report rates); None for an objective it does not bound."""
    history: list[dict]
    """Per training episode, in the training basis (``train_return``: the twin's noisy reward;
    ``train_basis_return``: noiseless, physical UAVs in the truth and virtual ones in the twin's model)."""
    seconds: float
    slots: int
    """Slots per episode of the scenario."""
    steps: int
    """Transitions collected (steps rounded up to whole batches)."""
    selections: list[dict] = field(default_factory=list)
    """The snapshot selector's rollouts: {"step", "score" (the return in the twin's own model),
    "seconds" (since the run started)}."""
    curve: list[dict] = field(default_factory=list)
    """The learning curve in the physical space: {"step", "physical_R"} every ``curve_every``
    transitions (the online network, before the snapshot selection)."""
    physical_uav_slots: int = 0
    """Physical UAV-slots of the training data: K per transition at each K the schedule flew."""

    @property
    def share_of_bound(self) -> float | None:
        return None if self.bound_return is None else self.physical_return / self.bound_return


def twin_error(env: MixedWorlds, cfg: DQNConfig) -> dict:
    """Where physical UAVs reported rates: the twin's channel at the end, and its error over the
    last episode against the delta the run was given (both variances of a rate, (bit/s/Hz)^2)."""
    cal = env.calibrator
    if cal is None:
        return {}
    ch = env.core.model.ch
    return {"twin_calibration": {"calibrated": cfg.calibrate, "theta": ch.theta, "g0_db": ch.g0_db,
                                 "residual_var": cal.last.get("twin_residual_var"), "residual_mean": cal.last.get("twin_residual_mean"),
                                 "delta_given": cfg.delta, "theta_share": cal.fit.share, "theta_identifiable": cal.fit.identifiable}}


def training_pricing(cfg: DQNConfig, k_transitions: dict, measured: dict) -> dict:
    """The measured costs' UAV-slots, and the cost of all the training data's physical flying:
    K UAV-slots per transition at each K the schedule flew, priced at the MAVLink worlds'
    measured rate per UAV-slot."""
    physical = sum(k * t for k, t in k_transitions.items())
    flown = cfg.mavlink_worlds * physical // cfg.n_envs
    out = {"training_measured_uav_slots": flown, "training_physical_uav_slots": physical,
           "training_physical_by_k": {str(k): k * t for k, t in sorted(k_transitions.items(), reverse=True)},
           "physical_schedule": cfg.schedule.text(), "priced_traffic_bytes": None, "priced_energy_j": None}
    if flown:
        out["priced_traffic_bytes"] = priced(measured["traffic_bytes"], flown, physical)
        out["priced_energy_j"] = priced(measured["energy_j"], flown, physical)
    return out


def cost_record(cfg: DQNConfig, k_transitions: dict, final: dict) -> dict:
    """result.json's training-cost fields from the run's final measurements."""
    return {"training_traffic_bytes": final["traffic_bytes"], "training_energy_j": final["energy_j"],
            **training_pricing(cfg, k_transitions, final), "training_cost_phases": final["phases"],
            "training_staleness": final["staleness"], "training_energy_unreported": final["unreported"],
            "training_energy_estimated": final["estimated"], "training_packs": final.get("packs", [])}
