"""The reference figures of a scenario (``mavtwin scenario``): the start, the static bound,
every model-based baseline and the episode upper bound on the twin's model, and where the
scenario's UAVs report a true world, the oracle's figures in it."""

from __future__ import annotations

from mavtwin.model import channel
from mavtwin.model.baseline_table import named_baselines
from mavtwin.model.baselines import best_placement
from mavtwin.model.episode_bound import episode_bound
from mavtwin.model.scenario import Scenario


def reference_figures(sc: Scenario, horizon: int = 3, beam: int = 16) -> dict:
    users = sc.user_xy()
    start = sc.hangar_tiles()
    placement = best_placement(sc)
    baselines = named_baselines(sc, horizon, beam)
    bound = placement.sum_rate * sc.episode.slots
    figures = {
        "start_sum_rate": float(channel.sum_rate_noiseless(start, users, sc.uavs.height_m, sc.channel)),
        "static_bound_per_slot": placement.sum_rate,
        "static_bound_per_user": placement.sum_rate / sc.users.count,
        "static_placement_xy_m": placement.xy.round(2).tolist(),
        "heuristic_return": baselines["heuristic"],
        "heuristic_share_of_bound": baselines["heuristic"] / bound,
        "baselines": {name: {"return": v, "share_of_bound": v / bound} for name, v in baselines.items()},
        # the episode upper bound takes the users to stand still: for moving ones it bounds nothing
        "episode_upper_bound": (ceiling := None if sc.moving else episode_bound(sc).upper),
        "episode_upper_bound_share": None if ceiling is None else ceiling / bound,
    }
    if sc.twin.physical_rates == "reported":  # an oracle's figures: the true world behind the wire
        from mavtwin.oracle.truth import world_baselines

        world = world_baselines(sc, horizon, beam)
        figures["true_world"] = {k: world[k] for k in ("measured", "trajectory_on_truth", "bound_return", "episode_upper_bound",
                                                       "value_of_truth")}
    return figures
