"""What the agent maximises, slot by slot: pure functions of each user's rate (its best UAV's).

Each objective J is a function of the users' mean rates over an episode of T slots, and the
slot reward is its increment scaled by T, so an episode's rewards sum to T x J:

- ``"sum"``: J = sum_n w_n mean_n, the weighted sum rate; its increment is the slot's
  weighted sum rate (the paper's R where every weight is 1).
- ``"proportional-fair"``: J = sum_n w_n log(1 + mean_n / floor). ``floor`` sets the scale at
  which a user's rate stops paying off linearly; a user served nothing adds 0.
- ``"worst-user"``: J = min_n mean_n (weights do not apply).

``cum`` is each user's rate summed over the episode's slots so far (E, N), zero at its
start. The fair objectives depend on it, which the observation (the UAVs' positions) does
not carry: the Q-network learns their expected increment from where the UAVs are, so in
this state they are not Markov, and the docs say so.
"""

from __future__ import annotations

import numpy as np


def increment(objective: str, rates: np.ndarray, cum: np.ndarray, weights: np.ndarray | None, slots: int,
              floor: float) -> tuple[np.ndarray, np.ndarray]:
    """(the slot's reward (E,), the sums after it (E, N)) from this slot's rates (E, N)."""
    after = cum + rates
    if objective == "sum":
        return (rates.sum(-1) if weights is None else rates @ weights), after
    if objective == "proportional-fair":
        scale = slots * floor
        gain = np.log1p(after / scale) - np.log1p(cum / scale)
        return slots * (gain.sum(-1) if weights is None else gain @ weights), after
    if objective == "worst-user":
        return after.min(-1) - cum.min(-1), after
    raise ValueError(f"unknown objective {objective!r}")


def episode_value(objective: str, means: np.ndarray, weights: np.ndarray | None, floor: float) -> float:
    """J of the users' mean rates (N,): what an episode's rewards sum to, over T."""
    means = np.asarray(means, dtype=float)
    w = np.ones(len(means)) if weights is None else weights
    if objective == "sum":
        return float(means @ w)
    if objective == "proportional-fair":
        return float(np.log1p(means / floor) @ w)
    if objective == "worst-user":
        return float(means.min())
    raise ValueError(f"unknown objective {objective!r}")
