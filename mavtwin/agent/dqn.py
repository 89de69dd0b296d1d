"""DQN over the mixed fleet: ``train(cfg)``, a loop that reads top to bottom and sees an env
and an agent.

It trains on ``MixedWorlds`` (E batched worlds: K noiseless UAVs, M-K virtual ones with the
twin's noise; the K physical UAVs of the first W worlds fly as MAVLink vehicles) and judges
the greedy policy in the physical space (every UAV noiseless). The reward is learned scaled
by the static-placement bound, so it lies in about [0, 1]; the raw sum rate is reported.
Its parts live beside it: ``learner`` (acting, replay, TD updates), ``run_log`` (CSV,
TensorBoard, progress), ``checkpoint``, ``supervisor`` (lost vehicles) and ``selection``.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch

from mavtwin.agent import checkpoint
from mavtwin.agent.config import DQNConfig, RunConfig
from mavtwin.agent.learner import Agent
from mavtwin.agent.physical_curve import PhysicalCurve
from mavtwin.agent.qnet import QNet
from mavtwin.agent.rollout import physical_return
from mavtwin.agent.run_log import RunLog
from mavtwin.agent.selection import SnapshotSelector
from mavtwin.agent.supervisor import FleetSupervisor, TrainingStopped
from mavtwin.agent.threads import torch_threads
from mavtwin.agent.warm_start import load_warm_start
from mavtwin.envs.truth import bound_return
from mavtwin.envs.worlds import MixedWorlds
from mavtwin.errors import ConfigError
from mavtwin.link.session import LinkError
from mavtwin.model.baselines import best_placement
from mavtwin.model.costs import priced
from mavtwin.model.scenario import load
from mavtwin.run.dir import RunDir
from mavtwin.twin.cost_phases import add_splits
from mavtwin.twin.physical import PhysicalUAVs


@dataclass
class TrainResult:
    qnet: QNet
    physical_return: float
    """Greedy policy's noiseless return over one episode (sum of per-slot sum rates)."""
    bound_return: float
    """episode.slots x the static-placement bound of the space it is judged in (the true
    world's where physical UAVs report rates)."""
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

    @property
    def share_of_bound(self) -> float:
        return self.physical_return / self.bound_return


@dataclass
class Loop:
    """The loop's own state: what a checkpoint holds beside the agent and the env."""

    obs: torch.Tensor
    ep_train: np.ndarray
    ep_phys: np.ndarray
    steps: int = 0
    history: list = field(default_factory=list)

    @classmethod
    def start(cls, obs: np.ndarray) -> Loop:
        """At the first slot of every world's episode."""
        return cls(torch.as_tensor(obs), np.zeros(len(obs)), np.zeros(len(obs)))

    def new_episodes(self, obs: np.ndarray) -> None:
        """The worlds' episodes were cut short: start over from ``obs``."""
        self.obs = torch.as_tensor(obs)
        self.episode_done()

    def episode_done(self) -> None:
        self.ep_train, self.ep_phys = np.zeros(len(self.obs)), np.zeros(len(self.obs))


def _resume_check(cfg: DQNConfig, saved: dict) -> None:
    """A resumed run must be the same experiment; only its length may grow."""
    defaults = asdict(DQNConfig())  # a field newer than the checkpoint had its default then
    for k, v in asdict(cfg).items():
        if k != "steps" and saved.get(k, defaults[k]) != v:
            raise ConfigError(f"cannot resume: config field {k} is {v!r} here but {saved.get(k)!r} in the checkpoint")


def train(cfg: DQNConfig, run: RunConfig = RunConfig(), run_dir: Path | str | None = None, resume: bool = False,
          progress: bool = False, on_episode=None) -> TrainResult:
    """Train under ``run.threads`` torch threads; see ``_train``."""
    with torch_threads(run.threads):
        return _train(cfg, run, run_dir, resume, progress, on_episode)


def _train(cfg: DQNConfig, run: RunConfig, run_dir: Path | str | None, resume: bool, progress: bool, on_episode) -> TrainResult:
    """Train; with ``run_dir``, write config, episode CSV, TensorBoard events and atomic
    checkpoints there, and with ``resume`` continue exactly where the last checkpoint left off.

    With ``cfg.mavlink_worlds`` W > 0 the physical UAVs of the first W worlds fly over
    MAVLink: ``run.vehicles`` (W*K URLs, world-major) and ``run.clock`` name them, or a
    lockstep fleet is launched. A lost vehicle is waited for (``run.rejoin_s``); if it does
    not come back, training stops with ``TrainingStopped`` after a checkpoint, and
    ``resume`` then starts the next episode. ``progress`` shows a progress display on
    stderr; ``on_episode(row)`` sees every episode row."""
    t0 = time.perf_counter()
    sc = load(cfg.scenario)
    m = sc.uavs.count
    if cfg.physical > m:
        raise ConfigError(f"bad DQNConfig value: physical={cfg.physical} (scenario has {m} UAVs)")
    if resume and run_dir is None:
        raise ConfigError("resume needs the run directory whose checkpoint it continues")
    rd = RunDir(run_dir) if run_dir is not None else None
    if rd is not None and not resume:
        rd.check_new()
    st = {}
    if resume:  # checked before any work, so a refused resume answers at once
        st = checkpoint.load(rd.path)
        _resume_check(cfg, st["config"])
    if run.warm_start and cfg.credit == "marginal":
        raise ConfigError("warm_start: a transitions file holds the fleet's sum rate only, not the marginal gains "
                          "credit 'marginal' learns from; train with credit 'shared'")
    scale = 1.0 / best_placement(sc).sum_rate
    agent = Agent(cfg, sc)
    env = MixedWorlds(sc, cfg.n_envs, physical=cfg.physical, delta=cfg.delta, noise_model=cfg.noise_model,
                      marginal=cfg.credit == "marginal", calibrate=cfg.calibrate, calibrate_every=cfg.calibrate_every)
    loop = Loop.start(env.reset(cfg.seed * 100_003 + np.arange(cfg.n_envs)))
    measured0 = {"traffic_bytes": 0, "energy_j": 0.0, "phases": None}  # by earlier sessions of this run
    warm = load_warm_start(agent.replay, run.warm_start, sc, scale, cfg.gamma, agent.qnet.inputs) if run.warm_start and not resume else 0
    if resume:
        agent.load_state(st["agent"])
        env.load_state(st["env"])
        loop = Loop(st["obs"], st["ep_train"], st["ep_phys"], st["steps"], st["history"])
        measured0, warm = st["measured"], st["warm"]
        if st["aborted"]:  # stopped mid-episode by a lost vehicle: start the next episode
            loop.new_episodes(env.next_episode())
            agent.drop_window()
        rd.rewrite_episodes(loop.history)
        rd.rewrite_curve(st.get("curve", []))
    if rd is not None:
        rd.write_config(cfg, run)
    log = RunLog(rd, cfg.steps, bool(cfg.mavlink_worlds), progress, on_episode, sc.episode.slots)
    if resume:
        log.note(f"resumed {rd.path} at step {loop.steps}")
    batches = -(-cfg.steps // cfg.n_envs)
    if batches * cfg.n_envs != cfg.steps:
        log.note(f"steps: {cfg.steps} rounded up to {batches * cfg.n_envs}, whole batches of {cfg.n_envs} worlds")
    select = SnapshotSelector(cfg, sc, loop.steps, st.get("best"))
    curve = PhysicalCurve(sc, cfg.curve_every, cfg.eval_episodes, st.get("curve"))
    ckpt = checkpoint.Checkpointer(rd.path, cfg.checkpoint_every, loop.steps) if rd is not None else None
    supervisor = FleetSupervisor(env, run.rejoin_s, log.note)

    def measured() -> dict:
        """Traffic and energy of the MAVLink vehicles over the whole run (resumes included)."""
        now = env.measured()
        return {"traffic_bytes": measured0["traffic_bytes"] + now["traffic_bytes"], "energy_j": measured0["energy_j"] + now["energy_j"]}

    def phases() -> dict:
        return add_splits(measured0.get("phases"), env.measured().get("phases"))

    def save(aborted: bool = False) -> None:
        ckpt.save({"config": asdict(cfg), "agent": agent.state(), "env": env.state(), "obs": loop.obs, "steps": loop.steps,
                   "history": loop.history, "ep_train": loop.ep_train, "ep_phys": loop.ep_phys, "best": select.best,
                   "measured": {**measured(), "phases": phases()}, "aborted": aborted, "warm": warm, "curve": curve.points},
                  loop.steps)

    def lost(exc: LinkError) -> None:
        """Wait for the vehicles; if they come back, drop the interrupted episode, else stop."""
        if supervisor.recover(exc, loop.steps):
            loop.new_episodes(env.next_episode())
            agent.drop_window()
            return
        where = "no run directory, so no checkpoint"
        if ckpt is not None:
            save(aborted=True)
            where = f"checkpoint saved in {rd.path}; bring the vehicles back and run again with --resume"
        raise supervisor.stopped(exc, loop.steps, where) from exc

    if cfg.mavlink_worlds:
        env.uavs = PhysicalUAVs(sc, cfg.mavlink_worlds, cfg.physical, list(run.vehicles) or None, run.clock,
                                log_dir=rd.path / "tlog" / "train" if rd is not None else None, signing_key_file=run.signing_key)
    losses: list[float] = []
    if curve.due(loop.steps):
        log.curve(curve.record(agent.qnet, loop.steps))  # the untrained network: where the curve starts
    try:
        try:
            env.home()
        except LinkError as exc:
            lost(exc)
        while loop.steps < cfg.steps:
            eps = cfg.epsilon(loop.steps)
            heads = agent.act(loop.obs, eps)
            try:
                out = env.step(heads)
            except LinkError as exc:  # nothing of this step is recorded: the state is consistent
                lost(exc)
                continue
            loop.steps += cfg.n_envs
            loop.ep_train += out.reward
            loop.ep_phys += out.sum_rate
            agent.record(loop.obs, heads, (out.reward if out.marginal is None else out.marginal) * scale, out.final_obs, out.truncated)
            loop.obs = torch.as_tensor(out.obs)
            if out.truncated.any():
                loop.history.append({"step": loop.steps, "train_return": float(loop.ep_train.mean()),
                                     "train_basis_return": float(loop.ep_phys.mean()), "epsilon": eps, **measured(),
                                     **env.episode_end()})
                log.episode(loop.history[-1], losses)
                losses = []
                loop.episode_done()
                try:
                    env.home()  # the worlds auto-reset: fly the vehicles back to the hangar
                except LinkError as exc:
                    lost(exc)
            losses += agent.learn(cfg.imitation(loop.steps))
            if curve.due(loop.steps):
                log.curve(curve.record(agent.qnet, loop.steps))
            if out.truncated.any():
                select.twin.model = env.core.model  # its virtual UAVs as the twin now models them (calibrated)
                select.offer(agent.qnet, loop.steps)
                if ckpt is not None and ckpt.due(loop.steps):
                    save()
        if cfg.curve_every and curve.points[-1]["step"] != loop.steps:
            log.curve(curve.record(agent.qnet, loop.steps))  # the last network, whatever the period
    finally:
        env.close()
        log.close()
    last = env.measured()
    final = {**measured(), "phases": phases(), "staleness": last["staleness"], "unreported": last.get("energy_unreported", []),
             "estimated": last.get("energy_estimated", {})}  # after the closing NAV_LAND and its ACK
    selected = select.finish(agent.qnet, loop.steps)
    phys = physical_return(agent.qnet, sc, cfg.eval_episodes)
    result = TrainResult(agent.qnet, phys, bound_return(sc), loop.history, time.perf_counter() - t0, sc.episode.slots, loop.steps,
                         [{"step": s["step"], "score": s["score"], "seconds": s["clock"] - t0} for s in select.scores],
                         curve.points)
    if rd is not None:
        torch.save({"qnet": agent.qnet.state_dict(), "obs_dim": 2 * m, "config": asdict(cfg)}, rd.path / "policy.pt")
        rd.write_result({"steps": loop.steps, "physical_return": phys, "bound_return": result.bound_return,
                         "selected_step": selected, "share_of_bound": result.share_of_bound, "seconds": result.seconds,
                         "curve_every": cfg.curve_every, "curve": curve.points, "curve_seconds": curve.seconds,
                         "mavlink_worlds": cfg.mavlink_worlds, "warm_start_transitions": warm,
                         "training_traffic_bytes": final["traffic_bytes"], "training_energy_j": final["energy_j"],
                         **training_pricing(cfg, loop.steps, final),
                         "training_cost_phases": final["phases"],
                         "training_staleness": final["staleness"], "training_energy_unreported": final["unreported"],
                         "training_energy_estimated": final["estimated"],
                         "rejoins": supervisor.rejoins, **twin_error(env, cfg)})
    return result


def twin_error(env: MixedWorlds, cfg: DQNConfig) -> dict:
    """Where physical UAVs reported rates: the twin's channel at the end, and its error over the
    last episode against the delta the run was given (both variances of a rate, (bit/s/Hz)^2)."""
    cal = env.calibrator
    if cal is None:
        return {}
    ch = env.core.model.ch
    return {"twin_calibration": {"calibrated": cfg.calibrate, "theta": ch.theta, "g0_db": ch.g0_db,
                                 "residual_var": cal.last.get("twin_residual_var"), "residual_mean": cal.last.get("twin_residual_mean"),
                                 "delta_given": cfg.delta}}


def training_pricing(cfg: DQNConfig, steps: int, measured: dict) -> dict:
    """The measured costs' UAV-slots, and the cost of all the training data's physical flying:
    K UAV-slots per transition, priced at the MAVLink worlds' measured rate per UAV-slot."""
    flown = cfg.mavlink_worlds * cfg.physical * (steps // cfg.n_envs)
    out = {"training_measured_uav_slots": flown, "training_physical_uav_slots": cfg.physical * steps,
           "priced_traffic_bytes": None, "priced_energy_j": None}
    if flown:
        out["priced_traffic_bytes"] = priced(measured["traffic_bytes"], flown, cfg.physical * steps)
        out["priced_energy_j"] = priced(measured["energy_j"], flown, cfg.physical * steps)
    return out


__all__ = ["DQNConfig", "RunConfig", "TrainResult", "TrainingStopped", "train"]
