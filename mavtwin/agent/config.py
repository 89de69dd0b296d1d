"""The trainer's typed configs: ``DQNConfig`` (the experiment) and ``RunConfig`` (where it runs).

A field's docstring is its help: the ``mavtwin train`` flags are made from these fields, so
names, defaults and help cannot drift apart.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from mavtwin.agent.k_schedule import KSchedule
from mavtwin.agent.threads import DEFAULT_THREADS
from mavtwin.errors import ConfigError, FieldError
from sim_vehicles.wire.signing import read_key
from sim_vehicles.wire.urls import parse as parse_url

STATES = ("positions", "rates", "plan")
"""What the Q-network reads (``mavtwin.agent.state`` builds each); named here, so that the
config and the command line check it without loading torch."""
_QUALITY = {"grad_steps": 4, "select_every": 10_000}
_FLEET = {**_QUALITY, "credit": "marginal", "guide": 0.5, "eps_fraction": 0.6}
PRESETS = {
    "tuned": {},
    "quality": _QUALITY,
    "fleet": _FLEET,
    "best-m4": {**_FLEET, "eps_fraction": 0.3, "grad_steps": 6},
    "fleet-imitate": {**_FLEET, "imitate": 3e-4},
    "paper": {"head": "joint", "double": False, "n_step": 1, "gamma": 0.99, "select_every": 0, "eps_per_uav": False,
              "state": "positions"},
}
"""'tuned': the defaults. 'quality': twice the gradient steps per transition and a snapshot
rollout every 10k transitions, the best return measured at 1M transitions (docs/learning.md, "The
recipe"), for about twice the compute. 'fleet': 'quality' with each UAV learning
from its own marginal gain, half its exploration along the heuristic's flight and epsilon
decaying over 60 % of the run, the best measured past M = 4 (docs/fleets.md). 'best-m4':
'fleet' with epsilon over 30 % of the run and 6 gradient steps per batched step, the best
measured at M = 4 (docs/learning.md, "The recipe"), for about three times 'tuned''s compute.
'fleet-imitate': 'fleet' with a weak pull toward the heuristic's headings (``imitate``), the
only recipe measured above the heuristic at M = 16 (docs/fleets.md).
'paper': the paper's plain DQN."""


@dataclass(frozen=True)
class DQNConfig:
    scenario: str = "paper"
    """Packaged scenario name or path to a .toml file."""
    physical: int = 0
    """K: UAVs without twin noise during training (the rest are virtual)."""
    physical_schedule: str = ""
    """K over the run: 'K0@0,K1@STEP,...' (a STEP may be a share of the run, '10%'), K never
    rising; each change at the first episode end from its STEP on, the physical UAVs then
    virtual on the calibrated model. '' keeps ``physical`` for the whole run."""
    delta: float = 0.8
    """Variance of the twin's rate noise on virtual UAVs."""
    noise_model: str = "per_pair"
    """'per_pair' (eq.2) or 'reward' (eq.5)."""
    seed: int = 0
    """Seeds the network, exploration, replay sampling and the envs' noise streams."""
    steps: int = 1_000_000
    """Environment transitions to collect, summed over the batched worlds (rounded up to
    whole batches of n_envs)."""
    n_envs: int = 128
    """Worlds stepped together."""
    head: str = "factored"
    """'factored' (one 4-way head per UAV) or 'joint' (4^M outputs, the paper's DQN)."""
    double: bool = True
    """Double DQN: the online net picks the next action, the target net values it."""
    n_step: int = 3
    """n of the n-step return."""
    gamma: float = 0.9
    """Discount; the task is nearly myopic (0.99 -> 0.9 was the largest single gain measured)."""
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
    """Share of steps over which epsilon decays linearly."""
    eps_per_uav: bool = True
    """Each UAV explores on its own with probability epsilon; False: the whole joint action
    is random with probability epsilon (SB3's and the paper's epsilon-greedy)."""
    guide: float = 0.0
    """Share of the exploratory headings taken from the fly-to-placement heuristic instead of
    at random (each UAV toward its slot of the static placement): 0 explores at random only."""
    imitate: float = 0.0
    """Weight of a large-margin loss (DQfD's, Hester et al. 2018) beside the TD loss: on every
    sampled state, each UAV's heuristic heading (toward its slot of the static placement)
    should be worth ``imitate_margin`` more than any other heading. The weight sets who wins
    where the TD targets disagree: at 1e-3 and above the greedy policy became the heuristic
    itself; at 3e-4 the TD targets moved it off in places (docs/fleets.md, "Fleets past the paper's
    four UAVs"). 0: off."""
    imitate_margin: float = 0.001
    """The margin of ``imitate``, in the scaled reward's units (a slot at the static bound
    earns 1; with credit 'marginal' each UAV earns its share of that, about 0.005 a slot at
    M = 16)."""
    imitate_decay: float = 0.0
    """Share of steps over which the ``imitate`` weight falls linearly to 0, handing the
    policy over to the TD targets alone; 0 keeps it constant."""
    max_grad_norm: float = 10.0
    """Gradient-norm clip."""
    hidden: int = 256
    """Width of the two hidden layers."""
    precision: str = "fp32"
    """'fp32', or 'bf16': the gradient steps' hidden-layer products in bfloat16, by a gradient
    derived by hand (agent/td_step.py). Faster where the CPU has AMX or AVX512-BF16, slower
    where it has neither; the parameters, Adam, the loss and acting stay fp32 (docs/speed.md, "Speed
    against Stable-Baselines3")."""
    state: str = "positions"
    """What the Q-network sees: 'positions' (the observation), 'rates' (the positions, and each
    UAV's share of the sum rate and of the users, and the sum rate over the bound) or 'plan'
    (the positions, and each UAV's offset to its slot of the heuristic's static placement)."""
    credit: str = "shared"
    """What each UAV's head learns from: 'shared', the fleet's sum rate (the paper's reward),
    or 'marginal', the UAV's own marginal gain, the sum rate less what it would be without
    that UAV (a difference reward). 'marginal' needs the factored head and the per-pair noise
    model."""
    eval_episodes: int = 1
    """Physical-space evaluation episodes (deterministic: greedy, noiseless), at the end and at
    every point of the learning curve."""
    curve_every: int = 10_000
    """Transitions between points of the learning curve: the greedy policy's R in the physical
    space (every UAV real and noiseless: the true world where the scenario has one), written
    to curve.csv. 0: no curve."""
    checkpoint_every: int = 50_000
    """Transitions between checkpoints (taken at episode ends) when a run directory is given."""
    select_every: int = 50_000
    """Transitions between greedy rollouts in the twin (same K, delta, noise as training);
    the snapshot with the best twin return is the one kept. 0 keeps the last snapshot."""
    select_episodes: int = 8
    """Twin episodes per selection rollout (different noise streams)."""
    mavlink_worlds: int = 1
    """Worlds (of n_envs) whose K physical UAVs fly as MAVLink vehicles: W*K vehicles. 0: every
    world's physical UAVs move in-process by the ideal rule (no MAVLink, no measured cost).
    With K = 0 there is nothing to fly, and it is 0."""
    calibrate: bool = True
    """Where the scenario's physical UAVs report their rates (twin.physical_rates = 'reported'):
    refit the twin's channel (exponent, g0, per-user residual map) to what they measured, so
    the virtual UAVs use the calibrated model. False: the twin keeps its scenario channel (its
    error is still measured and logged)."""
    calibrate_every: int = 1
    """Episodes between refits of the twin's channel."""

    def __post_init__(self) -> None:
        self._check_schedule()
        if self.physical == 0:
            object.__setattr__(self, "mavlink_worlds", 0)  # no physical UAV to fly
        checks = {
            "physical": (self.physical >= 0, "a whole number >= 0"),
            "delta": (self.delta >= 0 and math.isfinite(self.delta), "a finite number >= 0 (a variance)"),
            "noise_model": (self.noise_model in ("per_pair", "reward"), "'per_pair' or 'reward'"),
            "steps": (self.steps > 0, "a whole number > 0"),
            "n_envs": (self.n_envs >= 1, "a whole number >= 1"),
            "head": (self.head in ("joint", "factored"), "'joint' or 'factored'"),
            "n_step": (self.n_step >= 1, "a whole number >= 1"),
            "gamma": (0 <= self.gamma < 1, "in [0, 1)"),
            "lr": (self.lr > 0, "> 0"),
            "batch_size": (self.batch_size >= 1, "a whole number >= 1"),
            "buffer_size": (self.buffer_size >= self.batch_size, f"at least batch_size ({self.batch_size})"),
            "learning_starts": (self.learning_starts >= self.batch_size, f"at least batch_size ({self.batch_size})"),
            "grad_steps": (self.grad_steps >= 0, "a whole number >= 0"),
            "target_every": (self.target_every >= 1, "a whole number >= 1"),
            "eps_start": (0 <= self.eps_start <= 1, "in [0, 1]"),
            "eps_end": (0 <= self.eps_end <= 1, "in [0, 1]"),
            "eps_fraction": (0 < self.eps_fraction <= 1, "in (0, 1]"),
            "guide": (0 <= self.guide <= 1, "in [0, 1]"),
            "imitate": (self.imitate >= 0 and math.isfinite(self.imitate), "a finite number >= 0"),
            "imitate_margin": (self.imitate_margin >= 0 and math.isfinite(self.imitate_margin), "a finite number >= 0"),
            "imitate_decay": (0 <= self.imitate_decay <= 1, "in [0, 1]"),
            "max_grad_norm": (self.max_grad_norm > 0, "> 0"),
            "hidden": (self.hidden >= 1, "a whole number >= 1"),
            "precision": (self.precision in ("fp32", "bf16"), "'fp32' or 'bf16'"),
            "state": (self.state in STATES, "one of " + ", ".join(map(repr, STATES))),
            "credit": (self.credit in ("shared", "marginal"), "'shared' or 'marginal'"),
            "eval_episodes": (self.eval_episodes >= 1, "a whole number >= 1"),
            "curve_every": (self.curve_every >= 0, "a whole number >= 0"),
            "checkpoint_every": (self.checkpoint_every >= 1, "a whole number >= 1"),
            "select_every": (self.select_every >= 0, "a whole number >= 0"),
            "select_episodes": (self.select_episodes >= 1, "a whole number >= 1"),
            "mavlink_worlds": (0 <= self.mavlink_worlds <= self.n_envs, f"in [0, n_envs={self.n_envs}]"),
            "calibrate_every": (self.calibrate_every >= 1, "a whole number >= 1"),
        }
        bad = [k for k, (ok, _) in checks.items() if not ok]
        if bad:
            raise FieldError("DQNConfig", bad[0], getattr(self, bad[0]), checks[bad[0]][1])
        if self.credit == "marginal" and (self.head, self.noise_model) != ("factored", "per_pair"):
            raise ConfigError(f"bad DQNConfig value: credit='marginal' needs head 'factored' (one branch per UAV to credit) and "
                              f"noise_model 'per_pair' (the 'reward' model's noise is on the sum alone); got head {self.head!r}, "
                              f"noise_model {self.noise_model!r}")
        if self.imitate and self.precision != "fp32":
            raise ConfigError("bad DQNConfig value: imitate needs precision 'fp32' (the bf16 step's gradient is derived by "
                              "hand for the TD loss alone)")

    def _check_schedule(self) -> None:
        """A schedule sets K's start; a ``physical`` that disagrees with it is an error."""
        if not self.physical_schedule:
            return
        sched = KSchedule.parse(self.physical_schedule)
        sched.starts(self.steps)
        if self.physical not in (0, sched.first):
            raise ConfigError(f"bad DQNConfig value: physical={self.physical} but physical_schedule "
                              f"{self.physical_schedule!r} starts at K = {sched.first}")
        object.__setattr__(self, "physical", sched.first)
        object.__setattr__(self, "physical_schedule", "" if sched.constant else sched.text())

    @property
    def schedule(self) -> KSchedule:
        return KSchedule.parse(self.physical_schedule or self.physical)

    def epsilon(self, steps: int) -> float:
        """Exploration at ``steps`` transitions: linear from eps_start to eps_end."""
        return self.eps_end + (self.eps_start - self.eps_end) * max(0.0, 1 - steps / (self.eps_fraction * self.steps))

    def imitation(self, steps: int) -> float:
        """The ``imitate`` weight at ``steps`` transitions."""
        if not self.imitate_decay:
            return self.imitate
        return self.imitate * max(0.0, 1 - steps / (self.imitate_decay * self.steps))

    @classmethod
    def preset(cls, name: str, **overrides) -> DQNConfig:
        """A named preset (``PRESETS``, whose docstring says what each one holds); overrides
        win over it."""
        if name not in PRESETS:
            raise ConfigError(f"bad DQNConfig preset {name!r}: choose from {sorted(PRESETS)}")
        return cls(**{**PRESETS[name], **overrides})



def _is_number(text: str) -> bool:
    try:
        return math.isfinite(float(text))
    except ValueError:
        return False


@dataclass(frozen=True)
class RunConfig:
    """How a training run reaches its physical UAVs; saved with the run (``run_config.json``)."""

    vehicles: tuple[str, ...] = ()
    """URLs of the physical vehicles, world-major (world 0's K vehicles first); none: launch a
    lockstep sim-vehicles fleet and stop it at the end."""
    clock: str | None = None
    """Lockstep clock URL of that fleet; none with --vehicles: the vehicles run free."""
    signing_key: str | None = None
    """Path of a MAVLink 2 signing key file (a launched fleet gets it too); the key itself is
    never saved."""
    rejoin_s: float = 60.0
    """After a lost vehicle, wait this long for it to come back (0: stop at once)."""
    swap_s: float = 1800.0
    """After landing a vehicle for a new pack, wait this long for one; then save and stop."""
    sim_params: tuple[str, ...] = ()
    """Parameter overrides (NAME=VALUE) for the fleet the run launches, as sim-vehicles --param:
    BATT_CAPACITY=800 gives a small pack, so that swaps come within a short run."""
    warm_start: str | None = None
    """Put logged transitions (replay --to-transitions) in the replay buffer first."""
    threads: int = DEFAULT_THREADS
    """CPU threads for torch while training (the measured best on a 2-core machine is 1; see docs/speed.md, "Threads")."""

    def __post_init__(self) -> None:
        """Checked before a run writes anything: a bad argument leaves no run directory behind."""
        if not 1 <= self.threads <= 1024:
            raise ConfigError(f"bad RunConfig value: threads={self.threads!r} (must be in [1, 1024])")
        if not (self.rejoin_s >= 0 and math.isfinite(self.rejoin_s)):
            raise ConfigError(f"bad RunConfig value: rejoin_s={self.rejoin_s!r}")
        if not (self.swap_s >= 0 and math.isfinite(self.swap_s)):
            raise ConfigError(f"bad RunConfig value: swap_s={self.swap_s!r}")
        for p in self.sim_params:
            name, eq, value = p.partition("=")
            if not (name and eq) or not _is_number(value):
                raise ConfigError(f"bad RunConfig value: sim_params {p!r} (want NAME=VALUE, the value a number)")
        if self.sim_params and self.vehicles:
            raise ConfigError("--sim-params sets the parameters of the fleet a run launches; with --vehicles, set them "
                              "on those vehicles")
        if self.clock is not None and not self.vehicles:
            raise ConfigError("--clock names the lockstep clock of the fleet given with --vehicles: give --vehicles too")
        for u in self.vehicles:
            parse_url(u)
        if self.clock is not None:
            parse_url(self.clock, ("udpout",), "--clock URL")
        if self.signing_key is not None:
            read_key(self.signing_key)  # exists, private, 64 hex digits
        if self.warm_start is not None and not Path(self.warm_start).is_file():
            raise ConfigError(f"--warm-start {self.warm_start}: no such file (make one with 'mavtwin replay LOG --to-transitions FILE')")
