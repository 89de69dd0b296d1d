"""A run's report: report.md with a convergence PNG and a trajectory PNG over the user map.

Reads the run directory only (config.json, episodes.csv, result.json, evaluation.json).
"""

from __future__ import annotations

import csv
import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mavtwin.model.baseline_table import named_baselines
from mavtwin.model.baselines import assign_targets, best_placement
from mavtwin.model.scenario import load
from mavtwin.oracle.truth import world_baselines, world_placement
from mavtwin.plots import figure, legend_outside, moving_average, save, user_map
from mavtwin.run.dir import RunDir
from mavtwin.twin.cost_phases import energy_gaps, split_table


def _physical_line(cfg: dict, result: dict) -> str:
    w = result.get("mavlink_worlds", 0)
    if not w:
        return "The physical UAVs moved in-process by the ideal rule during training (no MAVLink)."
    return (f"During training the K physical UAVs of {w} of {cfg['n_envs']} batched worlds flew as MAVLink vehicles "
            f"({w * cfg['physical']} vehicles): {result['training_traffic_bytes'] / 1000:.1f} kB of sync traffic and "
            f"{result['training_energy_j'] / 1000:.1f} kJ of battery energy, as measured by the twin. The priced period "
            "runs from opening the links to each vehicle's ACK of the closing NAV_LAND; its bytes are those of the "
            "run's .tlog files. "
            + (f"Priced per physical UAV-slot, they stand for all {result['training_physical_uav_slots']} physical UAV-slots "
               f"of the training data (K per transition, in every world), against the {result['training_measured_uav_slots']} "
               f"flown on MAVLink: {result['priced_traffic_bytes'] / 1000:.1f} kB and {result['priced_energy_j'] / 1000:.1f} kJ, "
               "assuming every world's physical UAVs fly, talk and spend as the measured ones did."
               if result.get("priced_traffic_bytes") is not None else "")
            + "".join(f" {line[0].upper()}{line[1:]}." for line in energy_gaps(result.get("training_energy_unreported"),
                                                                              result.get("training_energy_estimated"))))


def _verdict(ret: float, heuristic: float, steps: int, flown: float | None = None) -> list[str]:
    """The trained policy against the heuristic in the physical space in-process (both on one
    basis), and, where it was flown, what MAVLink vehicles made of it (a basis the heuristic's
    figure does not share, so not set against it)."""
    over = "" if flown is None else (
        f" Flown by MAVLink vehicles it returned {flown:.0f}, {abs(ret - flown):.0f} {'less' if ret >= flown else 'more'} than "
        "in-process: the vehicles' acceleration and braking, which the in-process rule (the heuristic's, and that of most "
        "of the worlds the policy trained in) does not have.")
    if ret >= heuristic:
        return [f"In-process, the trained policy beats the fly-to-placement heuristic by {ret - heuristic:.0f} over the "
                f"episode.{over}", ""]
    why = (f"the run was short ({steps:,} transitions; the learning results in docs/learning.md are at 1M)"
           if steps < 1_000_000 else "this seed or configuration did not learn past it (see the learning results in docs/learning.md)")
    return [f"**In-process, the trained policy is below the fly-to-placement heuristic** ({ret:.0f} against {heuristic:.0f}, "
            f"{ret - heuristic:+.0f}). Most likely {why}.{over}", ""]


def _world_lines(result: dict, wb: dict) -> str:
    """What the true world means for this run's figures, and how wrong the twin was."""
    text = ("The physical UAVs measured a world that the twin's channel model gets wrong, and reported their users' rates "
            "over MAVLink. Every figure above is judged in that true world: the bound is the world's (an oracle's: "
            "only it knows the truth), and each model-based planner flew the headings it planned on the twin's model. "
            f"Knowing the truth is worth {100 * wb['value_of_truth']:.2f} % to the trajectory planner here.")
    cal = result.get("twin_calibration")
    if cal:
        how = "calibrated from the physical UAVs' reports" if cal["calibrated"] else "kept at the scenario's (calibration off)"
        text += (f" The twin's channel was {how}: exponent {cal['theta']:.3f}, g0 {cal['g0_db']:.2f} dB. Its error over the "
                 f"last training episode, measured - predicted rates, had variance {cal['residual_var']:.3f} (bit/s/Hz)^2 "
                 f"and mean {cal['residual_mean']:+.3f}: the twin's real delta, against the delta = {cal['delta_given']:g} "
                 "the run added to its virtual UAVs.")
    return text


@dataclass
class ReportData:
    """Everything the report shows, read and computed before anything is drawn."""

    run: Path
    cfg: dict
    result: dict
    ev: dict | None
    sc: object
    world: bool
    placement: object
    bound: float
    wb: dict | None
    baselines: dict
    curve_steps: np.ndarray
    curve_return: np.ndarray
    """The physical-space learning curve, as an episode's return."""
    train_steps: np.ndarray
    train_return: np.ndarray
    smooth_k: int
    """Episodes per point of the training return's moving average (0: too few to smooth)."""

    @property
    def heuristic(self) -> float:
        return self.baselines["heuristic"]

    def matched_optima(self) -> tuple[np.ndarray, np.ndarray]:
        """The evaluation flight's ends, each matched to a static optimum by the assignment of
        least total distance (the UAVs are interchangeable; exact up to 8 UAVs, nearest pair
        first past that: ``assign_targets``): (the optima in the ends' order, each UAV's
        distance to its own)."""
        ends = np.array(self.ev["trajectory_xy_m"])[-1]
        stars = self.placement.xy[assign_targets(ends, self.placement.xy)]
        return stars, np.linalg.norm(ends - stars, axis=1)


def gather(run: str | Path) -> ReportData:
    run = Path(run)
    rd = RunDir(run)
    cfg = rd.read_config()  # a folder that is no run: one line, not a traceback
    result = rd.read_result()
    ev_file = run / "evaluation.json"
    ev = json.loads(ev_file.read_text()) if ev_file.exists() else None
    with (run / "episodes.csv").open() as f:
        rows = list(csv.DictReader(f))
    curve_file = run / "curve.csv"
    with curve_file.open() if curve_file.exists() else open(os.devnull) as f:
        curve = list(csv.DictReader(f))
    sc = load(cfg["scenario"])
    world = sc.twin.physical_rates == "reported"
    placement = world_placement(sc) if world else best_placement(sc)
    wb = world_baselines(sc) if world else None
    ret = np.array([float(r["train_basis_return"]) for r in rows])
    bound = placement.sum_rate * sc.episode.slots if sc.has_static_bound else result["placement_return"]  # (a reference, no bound)
    return ReportData(run, cfg, result, ev, sc, world, placement, bound, wb,
                      wb["measured"] if world else named_baselines(sc),
                      np.array([float(p["step"]) for p in curve]),
                      np.array([float(p["physical_R"]) * sc.episode.slots for p in curve]),
                      np.array([float(r["step"]) for r in rows]), ret, max(5, len(ret) // 20) if len(ret) >= 5 else 0)


def _draw_convergence(d: ReportData) -> None:
    cfg = d.cfg
    fig, (ax, bx) = figure(9, 6, rows=2)
    if len(d.curve_steps):
        ax.plot(d.curve_steps, d.curve_return, "o-", ms=2.5, lw=1.2, label="the greedy policy in the physical space (the learning curve)")
    plain = d.sc.has_static_bound
    if plain:
        ax.axhline(d.bound, color="k", ls="--", lw=1, label="upper bound: the static optimum held every slot")
        ax.axhline(d.heuristic, color="tab:red", ls=":", lw=1.5, label="fly-to-placement heuristic (the baseline to beat)")
    else:  # the bound and the planners are the sum rate's: on this axis only the objective's reference
        ax.axhline(d.bound, color="k", ls="--", lw=1, label="the sum rate's static optimum held every slot (a reference, not a bound)")
    ax.axhline(d.result["physical_return"], color="tab:green", lw=1.5, label="the kept policy, judged in the physical space")
    ax.set_ylabel("episode sum rate, physical space\n(bit/s/Hz, summed over slots)" if plain else
                  f"episode {d.sc.reward.objective} objective J,\nphysical space (summed over slots)")
    legend_outside(ax)
    ax.set_title(f"Convergence: K={cfg['physical']} physical, delta={cfg['delta']:g}, seed {cfg['seed']}")
    bx.plot(d.train_steps, d.train_return, lw=0.8, alpha=0.6, color="tab:gray", label="each training episode (mean over the worlds, noiseless)")
    if k := d.smooth_k:
        bx.plot(d.train_steps[k - 1 :], moving_average(d.train_return, k), lw=2, color="tab:gray",
                label=f"the same, averaged over {k} episodes")
    bx.set_xlabel("transitions")
    bx.set_ylabel(f"episode {'return' if plain else 'J'}, training basis\n(physical UAVs in the truth,\nvirtual in the twin's model)")
    legend_outside(bx)
    save(fig, d.run / "convergence.png")


def _draw_trajectory(d: ReportData) -> None:
    sc = d.sc
    track = np.array(d.ev["trajectory_xy_m"])  # (slots + 1, M, 2)
    stars, _ = d.matched_optima()
    user_map(d.run / "trajectory.png", sc, {f"UAV {j + 1}": track[:, j] for j in range(track.shape[1])},
             "Physical-space flight (MAVLink vehicles)", stars=stars, style="-o")


def _policy_table(d: ReportData) -> list[str]:
    bound, result, ev, wb = d.bound, d.result, d.ev, d.wb
    lines = [
        "| policy | episode return | share of bound |",
        "| --- | --- | --- |",
        f"| static-placement bound x slots | {bound:.0f} | 100.0 % |",
        f"| trained, greedy, physical space (in-process) | {result['physical_return']:.0f} | {100 * result['physical_return'] / bound:.1f} % |",
    ]
    if ev is not None:
        lines.append(f"| trained, greedy, physical space over MAVLink | {ev['return']:.0f} | {100 * ev['return'] / bound:.1f} % |")
    labels = {"heuristic": "fly-to-placement heuristic", "greedy": "one-step greedy planner (noiseless model)"}

    def named(name: str) -> str:
        if d.world:  # every planner planned on the twin's model, and flew in the world
            return f"{labels.get(name, name + ' planner').split(' (noiseless')[0]}, planned on the twin's model ({wb['planned'][name]:.0f} there)"
        return labels.get(name, name + " planner (noiseless model)")

    lines += [f"| {named(name)} | {v:.0f} | {100 * v / bound:.1f} % |" for name, v in d.baselines.items()]
    if d.world:
        lines.append(f"| trajectory planner on the true world (an oracle) | {wb['trajectory_on_truth']:.0f} | "
                     f"{100 * wb['trajectory_on_truth'] / bound:.1f} % |")
        lines.append(f"| episode upper bound in the true world (any policy) | {wb['episode_upper_bound']:.0f} | "
                     f"{100 * wb['episode_upper_bound'] / bound:.1f} % |")
        lines += ["", _world_lines(result, wb)]
    return lines


def _objective_table(d: ReportData) -> list[str]:
    """A weighted or fair objective's figures: the heuristic, the planners and the bound all
    maximise the unweighted sum rate, so they are no yardstick here; the reference is the sum
    rate's static optimum, held every slot, scored by this objective."""
    result, ev, ref = d.result, d.ev, d.bound
    why = ("The users move, and the heuristic, the planners and the static bound place the UAVs for where the users stand "
           "when the episode starts" if d.sc.moving else "The heuristic, the planners and the static bound maximise the "
           "unweighted sum rate")
    lines = [f"The agent maximised the {d.sc.reward.objective} objective J" + (" over weighted users" if result.get("weighted") else "")
             + f". {why}, so they bound nothing here and are left out; the reference is that bound's placement held every "
             "slot, scored by J.", "",
             "| policy | episode J | against the reference |", "| --- | --- | --- |",
             f"| the sum rate's static optimum held every slot (reference) | {ref:.1f} | 100.0 % |",
             f"| trained, greedy, physical space (in-process) | {result['physical_return']:.1f} | {100 * result['physical_return'] / ref:.1f} % |"]
    if ev is not None:
        lines.append(f"| trained, greedy, physical space over MAVLink | {ev['return']:.1f} | {100 * ev['return'] / ref:.1f} % |")
    return lines


def _cost_sections(d: ReportData) -> list[str]:
    ev, result = d.ev, d.result
    lines = []
    if ev is not None:
        lines += ["## Cost report", "", "R is measured in the physical-space evaluation; traffic and energy are those of "
                  "the physical UAVs during training, priced per physical UAV-slot (above).", "", "```", ev["report"], "```", "",
                  f"The evaluation flight itself exchanged {ev['evaluation_traffic_bytes'] / 1000:.1f} kB and used "
                  f"{ev['evaluation_energy_j'] / 1000:.1f} kJ (all M vehicles; not priced)."
                  + "".join(f" {x[0].upper()}{x[1:]}." for x in energy_gaps(ev.get("evaluation_energy_unreported"),
                                                                            ev.get("evaluation_energy_estimated"))), ""]
    split = split_table({"training (measured)": result.get("training_cost_phases"),
                         "evaluation (not priced)": ev.get("evaluation_cost_phases") if ev else None})
    if split:
        lines += ["## Where the measured costs went", "", "Bring-up runs from first contact to every vehicle ready over "
                  "home; slots are the flown slots; homing is the flights back over the hangar between episodes; "
                  "landing is the closing exchange (the descent after the NAV_LAND ACK is the vehicle's own, not "
                  "priced). Each boundary is a battery sample asked for there.", "", *split, ""]
    return lines


def _made_by(result: dict, ev: dict | None) -> str:
    """The code and machine of the training (result.json) and of the evaluation (evaluation.json)."""
    line = f"Trained by commit `{result.get('commit', 'unknown')}` on {result.get('cpu', 'an unnamed CPU')}"
    if ev is not None:
        line += f"; evaluated by commit `{ev.get('commit', 'unknown')}` on {ev.get('cpu', 'an unnamed CPU')}"
    return line + "."


def write_report(run: str | Path) -> Path:
    d = gather(run)
    cfg, result, sc = d.cfg, d.result, d.sc
    _draw_convergence(d)
    if d.ev is not None:
        _draw_trajectory(d)
    lines = [
        f"# mavtwin run report: {d.run.name}",
        "",
        f"Scenario `{sc.name}`: N={sc.users.count}, M={sc.uavs.count}, {sc.episode.slots} slots. Trained with K={cfg['physical']} "
        f"noiseless and {sc.uavs.count - cfg['physical']} virtual UAVs at delta={cfg['delta']:g} ({cfg['noise_model']} noise), "
        f"{result['steps']} transitions, seed {cfg['seed']}, head `{cfg['head']}`, {result['seconds']:.1f} s.",
        "",
        _made_by(result, d.ev),
        "",
        _physical_line(cfg, result),
        "",
        *(_verdict(result["physical_return"], d.heuristic, result["steps"], None if d.ev is None else d.ev["return"])
          + _policy_table(d) if sc.has_static_bound else _objective_table(d)),
        "", "![convergence](convergence.png)", "",
        *_cost_sections(d),
    ]
    if d.ev is not None:
        _, dist = d.matched_optima()
        lines += ["![trajectory](trajectory.png)", "",
                  "Where the flight ended, against the static optima matched to the ends by the assignment of least total "
                  "distance (the UAVs are interchangeable): " + ", ".join(f"UAV {j + 1} {x:.1f} m" for j, x in enumerate(dist)) + ".", ""]
    (d.run / "report.md").write_text("\n".join(lines))
    return d.run / "report.md"
