"""Sentences computed from numbers: each function returns the finding its numbers support,
and nothing it would have to assume. A sign is stated only where the 95 % interval excludes
0; otherwise the sentence says that the runs do not resolve it. Pure."""

from __future__ import annotations

import numpy as np

from mavtwin.experiments.stats import AGREES, DISAGREES, fmt_ci, mean_ci, paired


def sign_of(x) -> int:
    """+1 or -1 where the 95 % interval of the mean over seeds excludes 0, else 0."""
    m, h = mean_ci(x)
    if not np.isfinite(h):
        return 0
    return 1 if m - h > 0 else -1 if m + h < 0 else 0


def bias(model: str, deltas, per_seed) -> str:
    """The twin's reward bias per slot (twin reward − true sum rate in training) for one noise
    model; ``per_seed`` (D, S) over the grid ``deltas``."""
    signs = [sign_of(b) for b in per_seed]
    up = [d for d, s in zip(deltas, signs) if s > 0]
    down = [d for d, s in zip(deltas, signs) if s < 0]
    cells = ", ".join(f"{fmt_ci(b, signed=True)} at δ = {d:g}" for d, b in zip(deltas, per_seed))
    if up and not down and len(up) == len(deltas):
        return (f"**{model}** noise biases the twin's reward upward at every δ of the sweep ({cells} per slot): "
                "a user takes the best of noisy rates, so a noisy twin makes virtual UAVs look better than they are.")
    if not up and not down:
        return f"**{model}** noise shows no bias in the twin's reward at any δ (every interval includes 0: {cells} per slot)."
    parts = ([f"upward at δ = {', '.join(f'{d:g}' for d in up)}"] if up else []) + \
            ([f"downward at δ = {', '.join(f'{d:g}' for d in down)}"] if down else [])
    return f"**{model}** noise biases the twin's reward {' and '.join(parts)}, and not resolved elsewhere ({cells} per slot)."


def floor(random_R, top, far_R, far_delta: float, model: str) -> str:
    """How much of the way from random headings (flown in the physical space) to all-physical
    R keeps at the sweep's largest δ; said only where all-physical clears the floor."""
    f, t, r = float(np.mean(random_R)), np.asarray(top, dtype=float), np.asarray(far_R, dtype=float)
    if sign_of(t - f) <= 0:
        return (f"**{model}**: all-physical ({fmt_ci(t, signed=True)[1:]}) does not clear random headings ({f:.1f}) at this budget, "
                "so no share of the way between them is given.")
    kept = (r.mean() - f) / (t.mean() - f)
    above = sign_of(r - f)
    where = "above" if above > 0 else "below" if above < 0 else "not distinguishable from"
    return (f"**{model}**: at the sweep's largest δ ({far_delta:g}) R is {where} random headings and keeps "
            f"{100 * kept:.0f} % of the way from them ({f:.1f}) to all-physical ({t.mean():.1f}).")


def past_heuristic(R, heuristic: float, seeds, who: str = "All-physical") -> tuple[bool, str]:
    """Whether the policy beats the heuristic on every seed and by an interval that excludes 0,
    and the sentence with the per-seed margins."""
    d = np.asarray(R, dtype=float) - heuristic
    every = bool((d > 0).all())
    verdict = paired(d, np.zeros_like(d)).verdict
    margins = ", ".join(f"{x:+.1f}" for x in d)
    if every and verdict == AGREES:
        head = f"{who} beats the fly-to-placement heuristic ({heuristic:.1f}) on every seed"
    elif verdict == AGREES:
        head = f"{who} beats the heuristic ({heuristic:.1f}) on average, but not on every seed"
    elif verdict == DISAGREES:
        head = f"{who} stays below the heuristic ({heuristic:.1f})"
    else:
        head = f"{who} cannot be told apart from the heuristic ({heuristic:.1f})"
    return every and verdict == AGREES, f"{head}: R − heuristic {fmt_ci(d, signed=True)} per slot; per seed {list(seeds)}: {margins}."


def corner(k: int, delta: float, m: int, delta_range: tuple[float, float]) -> bool:
    """Whether (K, δ) is a corner of G's space: all-physical, or all-virtual at an end of the δ span."""
    return k == m or (k == 0 and any(np.isclose(delta, e, rtol=0.02) for e in delta_range))


def chosen_at_price(break_even: dict) -> dict:
    """The break-even row G takes at the measured price: the best utility there."""
    return max(break_even["rows"], key=lambda r: r["u_at_price"])
