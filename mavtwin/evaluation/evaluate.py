"""Fly a trained policy in the physical space (all M UAVs as MAVLink vehicles, no noise) and
price the run: sum rate, every cost term, utility.

The cost terms are those of *training*: the sync traffic and battery energy of the physical
UAVs while the agent learned (result.json), because that is what the twin saves. They are
priced per physical UAV-slot: measured on the MAVLink worlds, scaled to every physical
UAV-slot of the training data (``costs.priced``); both figures are reported.
The evaluation flight's own traffic and energy are reported beside them, not priced: every
configuration pays the same for it.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch

from mavtwin.agent.qnet import QNet, build
from mavtwin.agent.rollout import rollout
from mavtwin.envs.worlds import MixedWorlds
from mavtwin.errors import UserError
from mavtwin.link.session import LinkError
from mavtwin.model import channel, costs, fairness, mobility
from mavtwin.model.scenario import Scenario, load
from mavtwin.oracle.truth import truth_of
from mavtwin.run.dir import RunDir
from mavtwin.run.provenance import stamp
from mavtwin.twin.physical import PhysicalUAVs


def load_policy(run: Path, cfg: dict, sc: Scenario) -> QNet:
    """The trained network of a run whose config.json is ``cfg``."""
    f = run / "policy.pt"
    if not f.exists():
        raise UserError(f"{run} has no policy.pt: train it to the end (or --resume it) first")
    saved = torch.load(f, map_location="cpu", weights_only=False)
    q = build(cfg, sc)
    q.load_state_dict(saved["qnet"])
    return q


def training_costs(trained: dict) -> dict:
    """The priced training costs of a result.json, and what they were priced from. A run with
    no MAVLink world measured nothing: its costs are 0, and nothing is extrapolated."""
    if trained.get("priced_traffic_bytes") is None:
        return {"traffic_bytes": trained.get("training_traffic_bytes", 0), "energy_j": trained.get("training_energy_j", 0.0)}
    return {"traffic_bytes": trained["priced_traffic_bytes"], "energy_j": trained["priced_energy_j"],
            "measured": {"traffic_bytes": trained["training_traffic_bytes"], "energy_j": trained["training_energy_j"],
                         "uav_slots": trained["training_measured_uav_slots"],
                         "priced_uav_slots": trained["training_physical_uav_slots"]}}


def physical_rates(sc: Scenario, xy: np.ndarray) -> np.ndarray:
    """(slots, N, M) rates in the physical space at UAV positions (slots, M, 2): the world's
    where the UAVs measure one, else the model's (which is then the truth)."""
    if sc.twin.physical_rates == "reported":
        return truth_of(sc).rates(xy)
    if sc.moving:  # the evaluation's one episode, the physical space's: the users where each slot ends
        return np.stack([channel.rates(p, mobility.users_at(sc, mobility.JUDGED_EPISODE, t + 1), sc.uavs.height_m, sc.channel)
                         for t, p in enumerate(xy)])
    return channel.rates(xy, sc.user_xy(), sc.uavs.height_m, sc.channel)


def evaluate_run(run: str | Path, vehicles: list[str] | None = None, clock: str | None = None,
                 signing_key_file: str | None = None) -> dict:
    run = Path(run)
    rd = RunDir(run)
    cfg = rd.read_config()
    sc = load(cfg["scenario"])
    q = load_policy(run, cfg, sc)
    m = sc.uavs.count
    if vehicles is not None and len(vehicles) != m:
        raise UserError(f"evaluate flies all M = {m} UAVs of scenario {sc.name!r} as MAVLink vehicles (the physical space): give "
                        f"{m} vehicle URLs with --vehicles, got {len(vehicles)}; or leave --vehicles out and it launches {m} "
                        "simulated ones")
    logs = rd.new_evaluation_dir()
    uavs = PhysicalUAVs(sc, 1, m, vehicles, clock, log_dir=logs, signing_key_file=signing_key_file)
    env = MixedWorlds(sc, 1, physical=m, delta=0.0, uavs=uavs)
    env.core.first_episode = np.uint64(mobility.JUDGED_EPISODE)  # moving users: the crowd every policy is judged on
    try:
        env.home()
        flown = rollout(q, env, [cfg["seed"]], track=True)
    except LinkError as exc:
        raise LinkError(f"evaluation stopped: {exc}") from exc
    finally:
        env.close()
    measured = env.measured()  # the flight's costs, up to the ACK of the closing NAV_LAND
    size = np.array(sc.size_m)
    track = [(o[0].reshape(-1, 2) * size).tolist() for o in flown.track_obs]
    slots = sc.episode.slots
    fair = fairness.summary(physical_rates(sc, np.array(track[1:])))  # the slot ends' positions, as the rewards had them
    trained = rd.read_result()
    # U's R is the sum rate whatever the agent maximised; a weighted or fair objective's return is shown beside it
    r = flown.physical / slots if sc.plain_reward else fair["sum_rate"]
    rep = costs.report(sc.costs, r, cfg["physical"], cfg["delta"], m, **training_costs(trained))
    objective = {} if sc.plain_reward else {"objective": sc.reward.objective}
    out = {**stamp(), "run": str(run), "tlog_dir": str(logs), "slots": slots, "return": flown.physical, **objective, **rep.as_dict(),
           "evaluation_traffic_bytes": measured["traffic_bytes"], "evaluation_energy_j": measured["energy_j"],
           "evaluation_cost_phases": measured["phases"], "training_cost_phases": trained.get("training_cost_phases"),
           "evaluation_energy_unreported": measured.get("energy_unreported", []),
           "evaluation_energy_estimated": measured.get("energy_estimated", {}),
           "staleness": measured["staleness"], "fairness": fair,
           "report": rep.format() + f"\nfairness: 5th-percentile user {fair['p5_user_rate']:.2f} bit/s/Hz, worst "
                                    f"{fair['min_user_rate']:.2f}, Jain's index {fair['jain_index']:.3f} (R {fair['sum_rate']:.1f})"
                     + ("" if sc.plain_reward else f"\nmaximised: the {sc.reward.objective} objective, J {flown.physical / slots:.2f} a slot")}
    text = json.dumps({**out, "trajectory_xy_m": track}) + "\n"
    (logs / "evaluation.json").write_text(text)  # each evaluation's own, beside its logs
    (run / "evaluation.json").write_text(text)  # the newest, which the report reads
    return out
