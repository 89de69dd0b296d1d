"""The keyword arguments every env here takes, checked in one place, and the worlds they make.

The single Gymnasium env, the vector env, the PettingZoo env and the SB3 VecEnv all take
the same scenario kwargs (``physical``, ``delta``, ``noise_model``, ``credit``) and the same
vehicle kwargs (``vehicles``, ``clock``, ``launch``, ``backend``, ``log_dir``,
``signing_key_file``), so one function turns them into the trainer's ``MixedWorlds``: E
batched worlds whose first W worlds fly their K physical UAVs as MAVLink vehicles.
"""

from __future__ import annotations

import operator

import numpy as np

from mavtwin.envs.worlds import MixedWorlds
from mavtwin.errors import ConfigError
from mavtwin.link.session import LinkError
from mavtwin.model.scenario import Scenario, load
from mavtwin.twin.physical import PhysicalUAVs

JOINT_MAX_M = 8
"""Largest fleet whose joint action space is the default (4^8 = 65,536 actions)."""
JOINT_LIMIT_M = 31
"""Largest fleet whose joint action still fits a 64-bit integer."""
CREDITS = ("shared", "marginal")
"""How a UAV is rewarded: the fleet's sum rate, or its own marginal gain (a difference reward)."""


def scenario_of(scenario: str | Scenario) -> Scenario:
    return scenario if isinstance(scenario, Scenario) else load(scenario)


def make_worlds(sc: Scenario, n_envs: int, *, physical: int = 0, delta: float | None = None, noise_model: str | None = None,
                credit: str = "shared", vehicles: list[str] | None = None, clock: str | None = None, launch: bool = False,
                physical_space: bool = False, backend: str = "mavlink", mavlink_worlds: int | None = None,
                log_dir: str | None = None, signing_key_file: str | None = None) -> MixedWorlds:
    """``n_envs`` worlds of ``sc``; K physical UAVs each (all M with ``physical_space``, noiseless).

    On the ``"mavlink"`` backend the first W worlds' physical UAVs are MAVLink vehicles:
    ``vehicles`` (W*K URLs, world-major, and ``clock`` for a lockstep fleet) or ``launch``
    (a lockstep fleet of W*K is started). W is ``mavlink_worlds``, else what the URLs make,
    else 1 with ``launch``. The other worlds move their physical UAVs in-process by the ideal
    rule, as the trainer's do. ``backend="ideal"`` puts every world in-process."""
    m = sc.uavs.count
    k = m if physical_space else _whole(physical, f"physical must be a whole number in [0, {m}]")
    if not 0 <= k <= m:
        raise ConfigError(f"physical must be in [0, {m}] for scenario {sc.name!r}, got {physical}")
    if backend not in ("mavlink", "ideal"):
        raise ConfigError(f"backend must be 'mavlink' or 'ideal', got {backend!r}")
    if credit not in CREDITS:
        raise ConfigError(f"credit must be one of {CREDITS}, got {credit!r}")
    if _whole(n_envs, "num_envs must be a whole number >= 1") < 1:
        raise ConfigError(f"num_envs must be a whole number >= 1, got {n_envs!r}")
    w = _mavlink_worlds(k, n_envs, backend, vehicles, launch, mavlink_worlds)
    worlds = MixedWorlds(sc, n_envs, physical=k, delta=0.0 if physical_space else delta, noise_model=noise_model,
                         marginal=credit == "marginal")
    if w:
        worlds.uavs = PhysicalUAVs(sc, w, k, None if launch else list(vehicles), clock, log_dir=log_dir,
                                   signing_key_file=signing_key_file)
    return worlds


def _mavlink_worlds(k: int, n_envs: int, backend: str, vehicles, launch: bool, asked: int | None) -> int:
    """W, the worlds whose physical UAVs fly over MAVLink (0: none)."""
    if not k or backend == "ideal":
        if asked:
            raise ConfigError(f"mavlink_worlds={asked} needs physical UAVs (physical >= 1) on the 'mavlink' backend")
        return 0
    if vehicles is None and not launch:
        raise ConfigError(f"{k} physical UAV(s) need vehicles=[{k} URLs per MAVLink world] (and clock= for lockstep) or launch=True; "
                          "or backend='ideal' to move them in-process")
    if vehicles is not None and launch:
        raise ConfigError("give vehicles= or launch=True, not both")
    if asked is None:
        if vehicles is None:
            asked = 1
        elif len(vehicles) % k:
            raise ConfigError(f"physical={k} but {len(vehicles)} vehicle URL(s) given: K URLs per MAVLink world, world-major")
        else:
            asked = len(vehicles) // k
    if not 1 <= _whole(asked, f"mavlink_worlds must be a whole number in [1, num_envs={n_envs}]") <= n_envs:
        raise ConfigError(f"mavlink_worlds must be a whole number in [1, num_envs={n_envs}], got {asked!r}")
    if vehicles is not None and len(vehicles) != asked * k:
        raise ConfigError(f"physical={k} x mavlink_worlds={asked} need {asked * k} vehicle URL(s), {len(vehicles)} given")
    return asked


def _whole(value, what: str) -> int:
    """``value`` as an int (numpy integers too); a bool, float or string is refused."""
    if isinstance(value, bool):
        raise ConfigError(f"{what}, got {value!r}")
    try:
        return operator.index(value)
    except TypeError:
        raise ConfigError(f"{what}, got {value!r}") from None


def action_mode(actions: str | None, m: int) -> str:
    """'joint' (one integer of 4^M per world; the default up to M = 8) or 'headings' (M of 0..3)."""
    mode = actions or ("joint" if m <= JOINT_MAX_M else "headings")
    if mode not in ("joint", "headings"):
        raise ConfigError(f"actions must be 'joint' or 'headings', got {actions!r}")
    if mode == "joint" and m > JOINT_LIMIT_M:
        raise ConfigError(f"actions='joint' needs M <= {JOINT_LIMIT_M} (4^M must fit 64 bits); M = {m}: use actions='headings'")
    return mode


def world_seed(seed: int | None, last: int | None, rng: np.random.Generator) -> tuple[int, list[int] | None]:
    """A one-world env's reset: (its seed, the seeds to restart the world with). A given seed
    restarts it; the first reset without one draws from ``rng``; later ones restart nothing
    (None: the world goes on to its next episode)."""
    if seed is None and last is not None:
        return last, None
    chosen = int(seed) if seed is not None else int(rng.integers(0, 2**62))
    return chosen, [chosen]


def start_episodes(worlds: MixedWorlds, seeds, restarted: bool) -> str | None:
    """A reset's work: new noise streams where ``seeds`` are given, else every world's next
    episode (unless the core already moved on at a time limit, ``restarted``); then the
    MAVLink vehicles flown home. The lost vehicle's message, or None."""
    if seeds is not None:
        worlds.reset(seeds)
    elif not restarted:
        worlds.next_episode()
    try:
        worlds.home()
    except LinkError as exc:
        return str(exc)
    return None
