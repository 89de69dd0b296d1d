"""What ``mavtwin reproduce`` trains: the plan (budget, seeds, δ grids) and its points.

A point is (K, δ, noise model). The design is made in three stages, because two of them
depend on what the first measured:

1. all-physical; all-virtual (K = 0) over a log grid of δ for each noise model (fig 3 and
   the twin's tolerance); K = 1 … M-1 at the paper's δ (fig 2 as the paper drew it).
2. K = 1 … M-1 again at the first grid δ past the per-pair 1 % tolerance, where fig 2's
   claim can be decided (K = 0 there is already measured).
3. G's proposal for each cost weight of figs 5-6, snapped to a grid of a few δ per decade
   so that neighbouring weights share a measured point;
4. the grid points that the surrogate cannot tell apart from its best, a few at most
   (``g_check``): G's choice is the best measured of its candidates.

Every point is trained under every seed of the plan: the seeds are the unit of pairing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

PER_PAIR, REWARD = "per_pair", "reward"
Point = tuple[int, float, str]


@dataclass(frozen=True)
class Plan:
    steps: int
    """Transitions per training run."""
    seeds: tuple[int, ...]
    n_envs: int
    per_pair_deltas: tuple[float, ...]
    """Fig 3's sweep for per-pair noise (eq. 2): a log scale from an exact twin to past collapse."""
    reward_deltas: tuple[float, ...]
    """The same for noise on the slot reward (eq. 5), which a policy averages out far longer."""
    paper_delta: float = 0.8
    """Fig 2 as the paper drew it, and the fixed twin of figs 5-6 (M virtual UAVs at this δ)."""
    factors: tuple[float, ...] = (0.25, 0.5, 1.0, 2.0, 4.0)
    """Figs 5-6: each cost weight times these."""
    snap_per_decade: int = 4
    resolve: bool = True
    """False for a smoke test: every verdict is "not resolved"."""
    preset: str = ""
    """The DQNConfig preset every run starts from ('': the config's defaults)."""
    precision: str = "fp32"
    """Every run's DQNConfig.precision, or 'auto': bf16 where the CPU multiplies it natively
    (AVX512-BF16, AMX), else fp32."""
    g_candidates: int = 2
    """Per set of weights, the grid points beside G's proposal that the surrogate cannot tell
    apart from its best, highest predicted first, that G compares by measurement."""
    g_extra: int = 4
    """At most this many of those candidates not yet measured are trained (stage 4), the
    default weights' first; the rest compare only what was measured."""

    def __post_init__(self) -> None:
        if self.paper_delta not in self.per_pair_deltas:
            raise ValueError(f"Plan: the paper's delta {self.paper_delta} must be on the per-pair grid")
        if 1.0 not in self.factors:
            raise ValueError(f"Plan: the factors must include 1 (the scenario's own weights), got {self.factors}")
        if len(self.seeds) < 2 or len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"Plan: at least 2 distinct seeds are needed for an interval, got {self.seeds}")


FULL = Plan(steps=300_000, seeds=tuple(range(10)), n_envs=128,
            per_pair_deltas=(0.1, 0.8, 8.0, 80.0, 800.0, 8e4, 8e7),
            reward_deltas=(0.1, 800.0, 8e4, 8e5, 8e6, 8e8), preset="best-m4", precision="auto")
"""The default: the budget and preset at which all-physical beat the heuristic on every seed
of the pilots on paper, paper-shadowed and paper-urban, and in the reproduces of the two
worlds (docs/experiments.md, "The default budget"). The δ grids keep their points where R
bends (flat stretches measured once at their ends). ``full_plan`` gives it per scenario."""
FP32_SCENARIOS = frozenset({"paper"})
"""Packaged scenarios whose default reproduce trains in fp32 where ``auto`` would take bf16.
On ``paper`` all-physical clears the heuristic by about 5 per slot (0.25 % of R): in bf16 one
seed of ten stayed below it (-1.8), in fp32 none did (+2.3 to +8.9), so the default pays fp32's
time there. The worlds clear it by 30 to 70 per slot and keep bf16."""
QUICK = Plan(steps=12_800, seeds=(0, 1), n_envs=64, per_pair_deltas=(0.1, 0.8, 800.0, 8e4), reward_deltas=(0.1, 8e4),
             factors=(1.0, 4.0), resolve=False)


def full_plan(scenario: str) -> Plan:
    """The default plan for ``scenario`` (a packaged name or a path): FULL, in fp32 where
    ``FP32_SCENARIOS`` says the margin over the heuristic needs it."""
    return replace(FULL, precision="fp32") if scenario in FP32_SCENARIOS else FULL


def first_stage(m: int, plan: Plan) -> list[Point]:
    pts = [(m, 0.0, PER_PAIR)] + [(0, d, PER_PAIR) for d in plan.per_pair_deltas] + [(0, d, REWARD) for d in plan.reward_deltas]
    pts += [(k, plan.paper_delta, PER_PAIR) for k in range(1, m)]
    return list(dict.fromkeys(pts))


def past(grid: tuple[float, ...], delta: float | None) -> float:
    """The first grid δ at or past ``delta`` (the last one when it is past the grid)."""
    return next((d for d in grid if delta is not None and d >= delta * (1 - 1e-9)), grid[-1])


def second_stage(m: int, plan: Plan, tolerance_1pc: float | None) -> tuple[float, list[Point]]:
    d = past(plan.per_pair_deltas, tolerance_1pc)
    return d, [(k, d, PER_PAIR) for k in range(1, m)]


def snap(k: int, delta: float, m: int, per_decade: int) -> Point:
    """G's choice on the measuring grid: δ rounded to ``per_decade`` steps a decade (none at K = M)."""
    if k >= m:
        return (m, 0.0, PER_PAIR)
    step = 1.0 / per_decade
    return (int(k), float(f"{10 ** (round(math.log10(delta) / step) * step):.4g}"), PER_PAIR)


def label(p: Point, m: int) -> str:
    k, d, model = p
    if k == m:
        return "all-physical"
    return f"K={k} ({m - k} virtual), delta={d:g}" + ("" if model == PER_PAIR else " (reward noise)")
