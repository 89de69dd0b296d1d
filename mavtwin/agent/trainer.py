"""The training run as an object with the parts SB3 names, each readable alone: set-up
(``__init__``: validate, build, restore a checkpoint), ``collect`` (one batched slot),
``learn`` (gradient steps, then what is due: the learning curve, snapshot selection,
checkpoints), the episode's log row, and ``finish`` (close, select, judge, write).

``run()`` is the loop and reads top to bottom. Each random stream has its own child of the
run's seed (``seeds.py``), so a seed gives the same run whatever order the parts draw in."""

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
from mavtwin.agent.rollout import physical_return
from mavtwin.agent.run_log import RunLog
from mavtwin.agent.seeds import run_seeds
from mavtwin.agent.selection import SnapshotSelector
from mavtwin.agent.supervisor import FleetSupervisor
from mavtwin.agent.train_result import TrainResult, cost_record, twin_error
from mavtwin.agent.warm_start import load_warm_start
from mavtwin.envs.physical_space import PhysicalSpace
from mavtwin.envs.worlds import MixedWorlds
from mavtwin.errors import ConfigError
from mavtwin.link.session import LinkError
from mavtwin.model.baselines import best_placement
from mavtwin.model.scenario import load
from mavtwin.run.dir import RunDir
from mavtwin.twin.cost_phases import add_splits
from mavtwin.twin.physical import PhysicalUAVs


@dataclass
class Loop:
    """The loop's own state: what a checkpoint holds beside the agent and the env."""

    obs: torch.Tensor
    ep_train: np.ndarray
    ep_phys: np.ndarray
    steps: int = 0
    history: list = field(default_factory=list)
    k_transitions: dict = field(default_factory=dict)
    """Transitions collected at each K ({K: transitions}): the schedule as it was flown."""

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


def check_resume(cfg: DQNConfig, saved: dict) -> None:
    """A resumed run must be the same experiment; only its length may grow."""
    defaults = asdict(DQNConfig())  # a field newer than the checkpoint had its default then
    for k, v in asdict(cfg).items():
        if k != "steps" and saved.get(k, defaults[k]) != v:
            raise ConfigError(f"cannot resume: config field {k} is {v!r} here but {saved.get(k)!r} in the checkpoint")


def _checked(cfg: DQNConfig, run: RunConfig, run_dir: Path | str | None, resume: bool) -> tuple[RunDir | None, dict]:
    """Every refusal before any work: the run directory and, on resume, the checkpoint."""
    m = load(cfg.scenario).uavs.count
    if cfg.physical > m:
        raise ConfigError(f"bad DQNConfig value: physical={cfg.physical} (scenario has {m} UAVs)")
    if resume and run_dir is None:
        raise ConfigError("resume needs the run directory whose checkpoint it continues")
    rd = RunDir(run_dir) if run_dir is not None else None
    if rd is not None and not resume:
        rd.check_new()
    saved = {}
    if resume:
        saved = checkpoint.load(rd.path)
        check_resume(cfg, saved["config"])
    if run.warm_start and cfg.credit == "marginal":
        raise ConfigError("warm_start: a transitions file holds the fleet's sum rate only, not the marginal gains "
                          "credit 'marginal' learns from; train with credit 'shared'")
    return rd, saved


class Trainer:
    def __init__(self, cfg: DQNConfig, run: RunConfig, run_dir: Path | str | None = None, resume: bool = False,
                 progress: bool = False, on_episode=None) -> None:
        self.t0 = time.perf_counter()
        self.cfg, self.run = cfg, run
        self.rd, saved = _checked(cfg, run, run_dir, resume)
        self.sc = sc = load(cfg.scenario)
        self.k_starts = cfg.schedule.starts(cfg.steps)  # (K, first transition) per phase, resolved once
        self.placement_return = None if sc.has_static_bound else PhysicalSpace(sc).placement_return()
        """Where no static bound applies: the bound's placement held an episode, scored by the objective."""
        # rewards learned in about [0, 1]: by the static bound's sum rate, or that reference's
        self.scale = 1.0 / (best_placement(sc).sum_rate if sc.has_static_bound else self.placement_return / sc.episode.slots)
        self.agent = Agent(cfg, sc)
        self.env = MixedWorlds(sc, cfg.n_envs, physical=cfg.physical, delta=cfg.delta, noise_model=cfg.noise_model,
                               marginal=cfg.credit == "marginal", calibrate=cfg.calibrate, calibrate_every=cfg.calibrate_every)
        self.loop = Loop.start(self.env.reset(run_seeds(cfg.seed, cfg.n_envs).worlds))
        self.measured0 = {"traffic_bytes": 0, "energy_j": 0.0, "phases": None}  # by earlier sessions of this run
        self.warm = 0
        if run.warm_start and not resume:
            self.warm = load_warm_start(self.agent.replay, run.warm_start, sc, self.scale, cfg.gamma, self.agent.qnet.inputs)
        self.retired: dict | None = None
        """The measured costs of the last fleet a K schedule landed (its staleness, its gaps)."""
        if resume:
            self._restore(saved)
        if self.rd is not None:
            self.rd.write_config(cfg, run)
        self.log = RunLog(self.rd, cfg.steps, bool(cfg.mavlink_worlds), progress, on_episode, sc.episode.slots,
                          "R" if sc.plain_reward else "J")
        self._say_start(resume)
        self.space = self.env.physical_space  # where the policy is judged: the agent sees scores, not the truth
        self.select = SnapshotSelector(cfg, self.env.twin_view(cfg.select_episodes), self.loop.steps, saved.get("best"))
        self.curve = PhysicalCurve(self.space, cfg.curve_every, cfg.eval_episodes, saved.get("curve"))
        self.ckpt = checkpoint.Checkpointer(self.rd.path, cfg.checkpoint_every, self.loop.steps) if self.rd is not None else None
        self.supervisor = FleetSupervisor(self.env, run.rejoin_s, self.log.note,
                                          self.rd.take_hand_back if self.rd is not None else None)
        if cfg.mavlink_worlds and self.env.physical:
            self._open_fleet(self.env.physical)
        self.losses: list[float] = []

    def _restore(self, st: dict) -> None:
        """The agent, the env and the loop as the checkpoint left them."""
        self.agent.load_state(st["agent"])
        self.env.load_state(st["env"])
        k_now = st.get("k_now", self.cfg.physical)
        self.loop = Loop(st["obs"], st["ep_train"], st["ep_phys"], st["steps"], st["history"],
                         st.get("k_transitions", {self.cfg.physical: st["steps"]}))
        if k_now != self.env.physical:  # a K schedule had moved on
            self.env.set_physical(k_now)
        self.measured0, self.warm = st["measured"], st["warm"]
        if st["aborted"]:  # stopped mid-episode by a lost vehicle: start the next episode
            self.loop.new_episodes(self.env.next_episode())
            self.agent.drop_window()
        self.rd.rewrite_episodes(self.loop.history)
        self.rd.rewrite_curve(st.get("curve", []))

    def _say_start(self, resume: bool) -> None:
        cfg = self.cfg
        if resume:
            self.log.note(f"resumed {self.rd.path} at step {self.loop.steps}")
        batches = -(-cfg.steps // cfg.n_envs)
        if batches * cfg.n_envs != cfg.steps:
            self.log.note(f"steps: {cfg.steps} rounded up to {batches * cfg.n_envs}, whole batches of {cfg.n_envs} worlds")

    # -- the loop -------------------------------------------------------------------------

    def run_all(self) -> TrainResult:
        if self.curve.due(self.loop.steps):
            self.log.curve(self.curve.record(self.agent.qnet, self.loop.steps))  # the untrained network: where the curve starts
        try:
            self._home()
            while self.loop.steps < self.cfg.steps:
                out = self.collect()
                if out is not None:
                    self.learn(out)
            if self.cfg.curve_every and self.curve.points[-1]["step"] != self.loop.steps:
                self.log.curve(self.curve.record(self.agent.qnet, self.loop.steps))  # the last network, whatever the period
        finally:
            self.env.close()
            self.log.close()
        return self.finish()

    def collect(self):
        """One batched slot: act, step, record the transitions; None where a vehicle was lost
        (nothing of that step is recorded, so the state stays consistent)."""
        loop, cfg = self.loop, self.cfg
        eps = cfg.epsilon(loop.steps)
        heads = self.agent.act(loop.obs, eps)
        try:
            out = self.env.step(heads)
        except LinkError as exc:
            self._lost(exc)
            return None
        loop.steps += cfg.n_envs
        loop.k_transitions[self.env.physical] = loop.k_transitions.get(self.env.physical, 0) + cfg.n_envs
        loop.ep_train += out.reward
        loop.ep_phys += out.objective
        reward = (out.reward if out.marginal is None else out.marginal) * self.scale
        self.agent.record(loop.obs, heads, reward, out.final_obs, out.truncated)
        loop.obs = torch.as_tensor(out.obs)
        if out.truncated.any():
            self._episode_end(eps)
        return out

    def _episode_end(self, eps: float) -> None:
        loop = self.loop
        loop.history.append({"step": loop.steps, "train_return": float(loop.ep_train.mean()),
                             "train_basis_return": float(loop.ep_phys.mean()), "epsilon": eps, **self._measured(),
                             **self.env.episode_end()})
        self.log.episode(loop.history[-1], self.losses)
        self.losses = []
        loop.episode_done()
        self._home(swaps=loop.steps < self.cfg.steps)  # the worlds auto-reset: fly the vehicles back to the hangar

    def learn(self, out) -> None:
        """Gradient steps, then whatever is due at this step."""
        steps = self.loop.steps
        self.losses += self.agent.learn(self.cfg.imitation(steps))
        if self.curve.due(steps):
            self.log.curve(self.curve.record(self.agent.qnet, steps))
        if out.truncated.any():
            self._follow_schedule(steps)
            self.select.twin.model = self.env.core.model  # its virtual UAVs as the twin now models them (calibrated)
            self.select.offer(self.agent.qnet, steps)
            if self.ckpt is not None and self.ckpt.due(steps):
                self._save()

    # -- vehicles, costs, checkpoints -----------------------------------------------------

    def _open_fleet(self, k: int) -> None:
        """The MAVLink vehicles of K = ``k``: of the given URLs, each world's first ``k``."""
        cfg, run, steps = self.cfg, self.run, self.loop.steps
        urls = list(run.vehicles)
        if urls and k != cfg.physical:
            urls = [urls[w * cfg.physical + j] for w in range(cfg.mavlink_worlds) for j in range(k)]
        logs = None
        if self.rd is not None:
            logs = self.rd.path / "tlog" / ("train" if k == cfg.physical and not steps else f"train-K{k}-from-{steps}")
        self.env.uavs = PhysicalUAVs(self.sc, cfg.mavlink_worlds, k, urls or None, run.clock, log_dir=logs,
                                     signing_key_file=run.signing_key, swap_s=run.swap_s, sim_params=run.sim_params,
                                     say=lambda line: self.log.note(f"step {self.loop.steps}: {line}"))

    def _follow_schedule(self, steps: int) -> None:
        """At an episode end: where the K schedule has moved on, land the vehicles of the
        UAVs that become virtual (their costs kept) and fly the rest on."""
        k = [k for k, start in self.k_starts if start <= steps][-1]
        if k == self.env.physical:
            return
        self.log.note(f"step {steps}: K {self.env.physical} -> {k}: the other UAVs are virtual from here, "
                      "on the twin's model as calibrated so far")
        if self.env.uavs is not None:
            self.env.uavs.close()  # lands them; the priced period ends with each NAV_LAND's ACK
            self.retired = self.env.measured()
            self.measured0 = {**self._measured(), "phases": self._phases()}
            self.env.uavs = None
        self.env.set_physical(k)
        if k and self.cfg.mavlink_worlds:
            self._open_fleet(k)
            self._home()
        self.select.twin = self.env.twin_view(self.cfg.select_episodes)

    def _home(self, swaps: bool = True) -> None:
        """Over the hangar for the next episode, with the pack swaps it needs (none after the last)."""
        try:
            self.env.home(swaps)
        except LinkError as exc:
            self._lost(exc)

    def _lost(self, exc: LinkError) -> None:
        """Wait for the vehicles; if they come back, drop the interrupted episode, else stop."""
        if self.supervisor.recover(exc, self.loop.steps):
            self.loop.new_episodes(self.env.next_episode())
            self.agent.drop_window()
            return
        where = "no run directory, so no checkpoint"
        if self.ckpt is not None:
            self._save(aborted=True)
            where = f"checkpoint saved in {self.rd.path}; bring the vehicles back and run again with --resume"
        raise self.supervisor.stopped(exc, self.loop.steps, where) from exc

    def _measured(self) -> dict:
        """Traffic and energy of the MAVLink vehicles over the whole run (resumes included)."""
        now = self.env.measured()
        return {"traffic_bytes": self.measured0["traffic_bytes"] + now["traffic_bytes"],
                "energy_j": self.measured0["energy_j"] + now["energy_j"]}

    def _phases(self) -> dict:
        return add_splits(self.measured0.get("phases"), self.env.measured().get("phases"))

    def _save(self, aborted: bool = False) -> None:
        loop = self.loop
        self.ckpt.save({"config": asdict(self.cfg), "agent": self.agent.state(), "env": self.env.state(), "obs": loop.obs,
                        "steps": loop.steps, "history": loop.history, "ep_train": loop.ep_train, "ep_phys": loop.ep_phys,
                        "best": self.select.best, "measured": {**self._measured(), "phases": self._phases()},
                        "aborted": aborted, "warm": self.warm, "curve": self.curve.points, "k_now": self.env.physical,
                        "k_transitions": loop.k_transitions}, loop.steps)

    # -- the end --------------------------------------------------------------------------

    def finish(self) -> TrainResult:
        """Select the snapshot, judge it in the physical space, write policy and result."""
        cfg, sc, steps = self.cfg, self.sc, self.loop.steps
        last = self.env.measured() if self.env.uavs is not None or self.retired is None else self.retired
        final = {**self._measured(), "phases": self._phases(), "staleness": last["staleness"],
                 "unreported": last.get("energy_unreported", []),
                 "estimated": last.get("energy_estimated", {}),
                 "packs": last.get("packs", [])}  # after the closing NAV_LAND and its ACK
        selected = self.select.finish(self.agent.qnet, steps)
        phys = physical_return(self.agent.qnet, self.space, cfg.eval_episodes)
        t0 = self.t0
        result = TrainResult(self.agent.qnet, phys, self.space.bound_return(), self.loop.history, time.perf_counter() - t0,
                             sc.episode.slots, steps,
                             [{"step": s["step"], "score": s["score"], "seconds": s["clock"] - t0} for s in self.select.scores],
                             self.curve.points, sum(k * t for k, t in self.loop.k_transitions.items()))
        if self.rd is not None:
            torch.save({"qnet": self.agent.qnet.state_dict(), "obs_dim": 2 * sc.uavs.count, "config": asdict(cfg)},
                       self.rd.path / "policy.pt")
            objective = {} if sc.has_static_bound else {"objective": sc.reward.objective, "weighted": bool(sc.users_w), "moving": sc.moving,
                                                    "placement_return": self.placement_return}
            self.rd.write_result({"steps": steps, "physical_return": phys, "bound_return": result.bound_return, **objective,
                                  "selected_step": selected, "share_of_bound": result.share_of_bound, "seconds": result.seconds,
                                  "curve_every": cfg.curve_every, "curve": self.curve.points, "curve_seconds": self.curve.seconds,
                                  "mavlink_worlds": cfg.mavlink_worlds, "warm_start_transitions": self.warm,
                                  **cost_record(cfg, self.loop.k_transitions, final), "rejoins": self.supervisor.rejoins, **twin_error(self.env, cfg)})
        return result
