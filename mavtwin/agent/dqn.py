"""DQN over the mixed fleet: one typed config, and ``train(cfg)`` that reads top to bottom.

It trains on ``BatchedMixedFleet`` (the in-process mixed fleet: K noiseless UAVs, M-K
virtual ones with the twin's noise) and judges the greedy policy in the physical space
(every UAV noiseless). The reward is learned scaled by the static-placement bound, so it
lies in about [0, 1]; the raw sum rate is what gets reported.
"""

from __future__ import annotations

import copy
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch

from .. import motion
from ..baselines import best_placement
from ..batched_env import BatchedMixedFleet, observe
from ..link.session import LinkError
from ..run_dir import RunDir
from ..scenario import load
from ..tb_events import EventWriter
from ..twin.worlds import PhysicalWorlds
from . import checkpoint
from .qnet import QNet
from .replay import NStep, Replay
from .rollout import evaluate, rollout
from .rollout import warm_start as load_warm_start


@dataclass(frozen=True)
class DQNConfig:
    scenario: str = "paper"
    """Packaged scenario name or path to a .toml file."""
    physical: int = 0
    """K: UAVs without twin noise during training (the rest are virtual)."""
    delta: float = 0.8
    """Variance of the twin's rate noise on virtual UAVs."""
    noise_model: str = "per_pair"
    """'per_pair' (eq.2) or 'reward' (eq.5)."""
    seed: int = 0
    """Seeds the network, exploration, replay sampling and the envs' noise streams."""
    total_steps: int = 200_000
    """Environment transitions to collect, summed over the batched envs."""
    n_envs: int = 64
    """Environments stepped together."""
    head: str = "factored"
    """'factored' (one 4-way head per UAV) or 'joint' (4^M outputs, the paper's DQN)."""
    double: bool = True
    """Double DQN: the online net picks the next action, the target net values it."""
    n_step: int = 3
    """n of the n-step return."""
    gamma: float = 0.9
    """Discount; the task is nearly myopic (DESIGN §2: 0.99 -> 0.9 was the largest gain)."""
    lr: float = 5e-4
    """Adam learning rate."""
    batch_size: int = 256
    """Transitions per gradient step."""
    buffer_size: int = 200_000
    """Replay capacity, transitions."""
    learning_starts: int = 5_000
    """Transitions collected before the first gradient step."""
    grad_steps: int = 2
    """Gradient steps per batched env step (2 at 128 envs: each transition sampled ~4 times)."""
    target_every: int = 500
    """Gradient steps between target-network copies."""
    eps_start: float = 1.0
    """Initial epsilon of epsilon-greedy exploration (per UAV heading)."""
    eps_end: float = 0.02
    """Final epsilon."""
    eps_fraction: float = 0.3
    """Share of total_steps over which epsilon decays linearly."""
    eps_per_uav: bool = True
    """Each UAV explores on its own with probability epsilon; False: the whole joint action
    is random with probability epsilon (SB3's and the paper's epsilon-greedy)."""
    max_grad_norm: float = 10.0
    """Gradient-norm clip."""
    hidden: int = 256
    """Width of the two hidden layers."""
    eval_episodes: int = 1
    """Physical-space evaluation episodes (deterministic: greedy, noiseless)."""
    checkpoint_every: int = 50_000
    """Transitions between checkpoints (taken at episode ends) when a run directory is given."""
    select_every: int = 50_000
    """Transitions between greedy rollouts in the twin (same K, delta, noise as training);
    the snapshot with the best twin return is the one kept. 0 keeps the last snapshot."""
    select_episodes: int = 8
    """Twin episodes per selection rollout (different noise streams)."""
    mavlink_worlds: int = 0
    """Worlds (of n_envs) whose K physical UAVs are MAVLink vehicles: W*K vehicles, flown in
    lockstep. 0: every world's physical UAVs move in-process by the ideal rule (no MAVLink)."""

    def __post_init__(self) -> None:
        checks = {
            "physical": self.physical >= 0,
            "delta": self.delta >= 0 and math.isfinite(self.delta),
            "noise_model": self.noise_model in ("per_pair", "reward"),
            "total_steps": self.total_steps > 0,
            "n_envs": self.n_envs >= 1,
            "head": self.head in ("joint", "factored"),
            "n_step": self.n_step >= 1,
            "gamma": 0 <= self.gamma < 1,
            "lr": self.lr > 0,
            "batch_size": self.batch_size >= 1,
            "buffer_size": self.buffer_size >= self.batch_size,
            "learning_starts": self.learning_starts >= self.batch_size,
            "grad_steps": self.grad_steps >= 0,
            "target_every": self.target_every >= 1,
            "eps_start": 0 <= self.eps_start <= 1,
            "eps_end": 0 <= self.eps_end <= 1,
            "eps_fraction": 0 < self.eps_fraction <= 1,
            "max_grad_norm": self.max_grad_norm > 0,
            "hidden": self.hidden >= 1,
            "eval_episodes": self.eval_episodes >= 1,
            "checkpoint_every": self.checkpoint_every >= 1,
            "select_every": self.select_every >= 0,
            "select_episodes": self.select_episodes >= 1,
            "mavlink_worlds": 0 <= self.mavlink_worlds <= self.n_envs and (self.physical > 0 or self.mavlink_worlds == 0),
        }
        bad = [k for k, ok in checks.items() if not ok]
        if bad:
            raise ValueError(f"bad DQNConfig value: {bad[0]}={getattr(self, bad[0])!r}")

    @classmethod
    def preset(cls, name: str, **overrides) -> DQNConfig:
        """'tuned' (the defaults) or 'paper': the paper's plain DQN (eq.7), a joint 4^M head,
        one-step targets, no double DQN, gamma 0.99, joint epsilon-greedy, the last snapshot."""
        base = {"tuned": {}, "paper": {"head": "joint", "double": False, "n_step": 1, "gamma": 0.99, "select_every": 0, "eps_per_uav": False}}
        if name not in base:
            raise ValueError(f"bad DQNConfig preset {name!r}: choose from {sorted(base)}")
        return cls(**{**base[name], **overrides})


@dataclass
class TrainResult:
    qnet: QNet
    physical_return: float
    """Greedy policy's noiseless return over one episode (sum of per-slot sum rates)."""
    bound_return: float
    """episode.slots x the static-placement bound."""
    history: list[dict]
    seconds: float
    slots: int
    """Slots per episode of the scenario."""

    @property
    def share_of_bound(self) -> float:
        return self.physical_return / self.bound_return


def _adam(qnet: QNet, lr: float) -> torch.optim.Adam:
    """Fused Adam (one kernel for all parameters: ~1.5x faster gradient steps on CPU here),
    where this torch has it for CPU; the plain one otherwise."""
    try:
        return torch.optim.Adam(qnet.parameters(), lr=lr, fused=True)
    except (RuntimeError, TypeError, ValueError):
        return torch.optim.Adam(qnet.parameters(), lr=lr)


def _resume_check(cfg: DQNConfig, saved: dict) -> None:
    """A resumed run must be the same experiment; only its length may grow."""
    for k, v in asdict(cfg).items():
        if k not in ("total_steps",) and saved.get(k) != v:
            raise ValueError(f"cannot resume: config field {k} is {v!r} here but {saved.get(k)!r} in the checkpoint")


class TrainingStopped(RuntimeError):
    """A physical vehicle was lost mid-run; the run directory holds a checkpoint to resume."""


def train(cfg: DQNConfig, log=None, run_dir: Path | str | None = None, resume: bool = False,
          vehicles: list[str] | None = None, clock: str | None = None, warm_start: str | Path | None = None,
          signing_key_file: str | None = None, rejoin_s: float = 60.0, say=None) -> TrainResult:
    """Train; with ``run_dir``, write config, episode CSV and atomic checkpoints there, and
    with ``resume`` continue exactly where the last checkpoint left off.

    With ``cfg.mavlink_worlds`` W > 0, the physical UAVs of the first W worlds fly over
    MAVLink: ``vehicles`` (W*K URLs, world-major) and ``clock`` (lockstep clock URL) name
    them, or a lockstep fleet is launched. A lost vehicle stops training with
    ``TrainingStopped`` after a checkpoint; ``resume`` then starts the next episode.

    ``warm_start``: a transitions file (``mavtwin replay --to-transitions``) put in the
    replay buffer before the first step, as one-step transitions (discount gamma).

    A lost vehicle is first waited for, up to ``rejoin_s`` seconds (a launched fleet that
    died is relaunched): if every vehicle comes back, the interrupted episode is dropped and
    training goes on; otherwise it stops as above. ``say`` gets one-line notices."""
    t0 = time.perf_counter()
    sc = load(cfg.scenario)
    m = sc.uavs.count
    if cfg.physical > m:
        raise ValueError(f"bad DQNConfig value: physical={cfg.physical} (scenario has {m} UAVs)")
    run = RunDir(run_dir) if run_dir is not None else None
    torch.manual_seed(cfg.seed)
    gen = torch.Generator().manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    scale = 1.0 / best_placement(sc).sum_rate
    env = BatchedMixedFleet(sc, cfg.n_envs, physical=cfg.physical, delta=cfg.delta, noise_model=cfg.noise_model)
    obs = torch.as_tensor(env.reset(cfg.seed * 100_003 + np.arange(cfg.n_envs)))
    qnet = QNet(obs.shape[1], m, cfg.head, cfg.hidden)
    target = copy.deepcopy(qnet)
    opt = _adam(qnet, cfg.lr)
    replay = Replay(cfg.buffer_size, obs.shape[1], m)
    nstep = NStep(cfg.n_step, cfg.gamma)
    history, ep_train, ep_phys, updates, steps = [], np.zeros(cfg.n_envs), np.zeros(cfg.n_envs), 0, 0
    measured0 = {"traffic_bytes": 0, "energy_j": 0.0}  # by earlier sessions of this run
    warm = 0
    if warm_start is not None and not resume:  # a resumed buffer already holds them
        warm = load_warm_start(replay, warm_start, sc, scale, cfg.gamma)
    if resume:
        st = checkpoint.load(run.path)
        _resume_check(cfg, st["config"])
        qnet.load_state_dict(st["qnet"])
        target.load_state_dict(st["target"])
        opt.load_state_dict(st["opt"])
        replay.load_state_dict(st["replay"])
        nstep.window = st["nstep"]
        env.load_state(st["env"])
        obs, steps, updates, history = st["obs"], st["steps"], st["updates"], st["history"]
        ep_train, ep_phys = st["ep_train"], st["ep_phys"]
        rng.bit_generator.state = st["rng"]
        gen.set_state(st["gen"])
        measured0 = st.get("measured", measured0)
        warm = st.get("warm", 0)
        if st.get("aborted"):  # stopped mid-episode by a lost vehicle: start the next episode
            env.next_episode(np.ones(cfg.n_envs, dtype=bool))
            obs = torch.as_tensor(observe(env.xy, sc))
            nstep.window = []
            ep_train, ep_phys = np.zeros(cfg.n_envs), np.zeros(cfg.n_envs)
        run.rewrite_episodes(history)
    tb = None
    if run is not None:
        run.write_config(cfg)
        tb = EventWriter(run.path)
    losses: list[float] = []
    next_ckpt = steps + cfg.checkpoint_every
    # Snapshot selection sees only the twin (noisy for virtual UAVs), never the physical truth.
    twin_eval = BatchedMixedFleet(sc, cfg.select_episodes, physical=cfg.physical, delta=cfg.delta, noise_model=cfg.noise_model)
    select_seeds = 10**9 + cfg.seed * 1000 + np.arange(cfg.select_episodes)
    best = st.get("best") if resume else None
    next_select = (steps // cfg.select_every + 1) * cfg.select_every if cfg.select_every else None

    def measured() -> dict:
        """Traffic and energy of the MAVLink vehicles over the whole run (resumes included)."""
        return {"traffic_bytes": measured0["traffic_bytes"] + (worlds.traffic_bytes() if worlds else 0),
                "energy_j": measured0["energy_j"] + (worlds.energy_j() if worlds else 0.0)}

    def save(aborted: bool = False) -> None:
        checkpoint.save({
            "format": "mavtwin-dqn-1", "config": asdict(cfg), "steps": steps, "updates": updates,
            "history": history, "ep_train": ep_train, "ep_phys": ep_phys, "obs": obs,
            "qnet": qnet.state_dict(), "target": target.state_dict(), "opt": opt.state_dict(),
            "replay": replay.state_dict(), "nstep": nstep.window, "env": env.state(),
            "rng": rng.bit_generator.state, "gen": gen.get_state(), "best": best,
            "measured": measured(), "aborted": aborted, "warm": warm,
        }, run.path)

    rejoins = 0

    def recover(exc: LinkError) -> bool:
        """Wait for the vehicles to come back; on success drop the interrupted episode."""
        nonlocal obs, ep_train, ep_phys, rejoins
        if worlds is None or rejoin_s <= 0:
            return False
        if say:
            say(f"step {steps}: {exc}; waiting up to {rejoin_s:.0f} s for the vehicles to come back")
        deadline = time.monotonic() + rejoin_s
        while True:  # on a lossy link the homing flight can lose them again: keep trying
            try:
                worlds.rejoin(max(1.0, deadline - time.monotonic()))
                worlds.home()
                break
            except LinkError:
                if time.monotonic() >= deadline:
                    return False
        env.next_episode(np.ones(cfg.n_envs, dtype=bool))
        obs = torch.as_tensor(observe(env.xy, sc))
        nstep.window = []
        ep_train, ep_phys = np.zeros(cfg.n_envs), np.zeros(cfg.n_envs)
        rejoins += 1
        if say:
            say(f"step {steps}: the vehicles are back; the interrupted episode is dropped")
        return True

    def stop(exc: LinkError):
        where = "no run directory, so no checkpoint"
        if run is not None:
            save(aborted=True)
            where = f"checkpoint saved in {run.path}; bring the vehicles back and run again with --resume"
        raise TrainingStopped(f"training stopped at step {steps}: a physical vehicle was lost ({exc}); {where}") from exc

    worlds = None
    if cfg.mavlink_worlds:
        worlds = PhysicalWorlds(sc, cfg.mavlink_worlds, cfg.physical, vehicles, clock,
                                log_dir=run.path / "tlog" / "train" if run is not None else None,
                                signing_key_file=signing_key_file)
    try:
        if worlds is not None:
            try:
                worlds.home()
            except LinkError as exc:
                stop(exc)
        while steps < cfg.total_steps:
            eps = cfg.eps_end + (cfg.eps_start - cfg.eps_end) * max(0.0, 1 - steps / (cfg.eps_fraction * cfg.total_steps))
            with torch.no_grad():
                heads = qnet.greedy(obs).numpy()
            explore = rng.random(heads.shape if cfg.eps_per_uav else (len(heads), 1)) < eps
            heads = np.where(explore, rng.integers(0, 4, heads.shape), heads)
            try:
                out = env.step(motion.encode(heads), physical=worlds.hook if worlds else None)
            except LinkError as exc:  # nothing of this step is recorded: the state is consistent
                if recover(exc):
                    continue
                stop(exc)
            steps += cfg.n_envs
            ep_train += out.reward
            ep_phys += out.sum_rate
            trunc = torch.as_tensor(out.truncated)
            for tr in nstep.push(obs, torch.as_tensor(heads), torch.as_tensor(out.reward * scale, dtype=torch.float32),
                                 torch.as_tensor(out.final_obs), trunc):
                replay.add(*tr)
            obs = torch.as_tensor(out.obs)
            if out.truncated.any():
                history.append({"step": steps, "train_return": float(ep_train.mean()), "sum_rate_return": float(ep_phys.mean()),
                                "epsilon": eps, **measured()})
                if run is not None:
                    run.append_episode(history[-1])
                    tb.scalars(steps, {
                        "charts/train_return": history[-1]["train_return"],
                        "charts/sum_rate_return": history[-1]["sum_rate_return"],
                        "charts/epsilon": eps,
                        "costs/traffic_kB": history[-1]["traffic_bytes"] / 1000,
                        "costs/energy_kJ": history[-1]["energy_j"] / 1000,
                        **({"losses/td_loss": float(np.mean(losses))} if losses else {}),
                    })
                    losses = []
                if log:
                    log(history[-1])
                ep_train, ep_phys = np.zeros(cfg.n_envs), np.zeros(cfg.n_envs)
                if worlds is not None:
                    try:
                        worlds.home()  # the worlds auto-reset: fly the vehicles back to the hangar
                    except LinkError as exc:
                        if not recover(exc):
                            stop(exc)
            if replay.size >= cfg.learning_starts:
                for _ in range(cfg.grad_steps):
                    o, h, ret, o2, disc = replay.sample(cfg.batch_size, gen)
                    with torch.no_grad():  # TD target: n-step return + discounted bootstrap
                        y = ret + disc * target.max_value(o2, qnet if cfg.double else None)
                    loss = torch.nn.functional.smooth_l1_loss(qnet.value(o, h), y)
                    losses.append(loss.item())
                    opt.zero_grad()
                    loss.backward()
                    torch.nn.utils.clip_grad_norm_(qnet.parameters(), cfg.max_grad_norm)
                    opt.step()
                    updates += 1
                    if updates % cfg.target_every == 0:
                        target.load_state_dict(qnet.state_dict())
            if next_select is not None and out.truncated.any() and steps >= next_select:
                next_select += cfg.select_every
                score = rollout(qnet, twin_eval, select_seeds)[0]
                if best is None or score > best["score"]:
                    best = {"score": score, "step": steps, "qnet": copy.deepcopy(qnet.state_dict())}
            if run is not None and out.truncated.any() and steps >= next_ckpt:
                next_ckpt = steps + cfg.checkpoint_every
                save()
        final_measured = measured()
        stale = worlds.staleness() if worlds is not None else None
    finally:
        if worlds is not None:
            worlds.close()
        if tb is not None:
            tb.close()
    if best is not None:
        last = rollout(qnet, twin_eval, select_seeds)[0]
        if last >= best["score"]:
            best = {"score": last, "step": steps, "qnet": copy.deepcopy(qnet.state_dict())}
        qnet.load_state_dict(best["qnet"])
    phys = evaluate(qnet, sc, cfg.eval_episodes)
    result = TrainResult(qnet, phys, sc.episode.slots / scale, history, time.perf_counter() - t0, sc.episode.slots)
    if run is not None:
        torch.save({"qnet": qnet.state_dict(), "obs_dim": obs.shape[1], "config": asdict(cfg)}, run.path / "policy.pt")
        run.write_result({"steps": steps, "physical_return": phys, "bound_return": result.bound_return,
                          "selected_step": best["step"] if best else steps,
                          "share_of_bound": result.share_of_bound, "seconds": result.seconds,
                          "mavlink_worlds": cfg.mavlink_worlds, "warm_start_transitions": warm, "training_traffic_bytes": final_measured["traffic_bytes"],
                          "training_energy_j": final_measured["energy_j"], "training_staleness": stale,
                          "rejoins": rejoins})
    return result


__all__ = ["DQNConfig", "TrainResult", "TrainingStopped", "train", "evaluate", "asdict"]
