"""Where the measured costs went: bring-up, slots, homing, landing and pack swaps, per vehicle (sans-IO).

The paper prices the sync traffic and battery energy of the physical UAVs as if every byte and
joule served the slots. A real flight also spends them getting ready (streams, mode, arming,
the climb), flying home between episodes and closing. The fleet driver switches phase at each
boundary with fresh readings (a BATTERY_STATUS asked for then), and this ledger books each
vehicle's (bytes, joules) since the last switch to the phase that ended. The phases sum to the
totals exactly.
"""

from __future__ import annotations

from dataclasses import dataclass, field

PHASES = ("bring_up", "slots", "homing", "landing", "swap")
"""bring_up: first contact to ready over home; slots: the flown slots; homing: back over the
hangar between episodes; landing: the closing exchange (REQUEST_MESSAGE, NAV_LAND, answers);
swap: pack swaps between episodes (landing for one, the wait, the bring-up after), the rest
of the fleet holding over home meanwhile."""
_ZERO = {"traffic_bytes": 0, "energy_j": 0.0}


@dataclass
class CostLedger:
    n: int
    phase: str = "bring_up"
    totals: dict = field(default_factory=lambda: {p: [0.0, 0.0] for p in PHASES})
    """phase -> [bytes, joules], over all vehicles and closed stretches."""
    _at: list = field(default_factory=list)

    def __post_init__(self) -> None:
        self._at = self._at or [(0.0, 0.0)] * self.n

    def switch(self, phase: str, readings: list[tuple[float, float]]) -> None:
        """Book everything since the last switch to the current phase; ``phase`` starts now.
        ``readings``: per vehicle (bytes both ways, joules), cumulative."""
        if phase not in PHASES:
            raise ValueError(f"unknown cost phase {phase!r}; one of {PHASES}")
        self._book(readings)
        self.phase = phase

    def _book(self, readings) -> None:
        t = self.totals[self.phase]
        for (b, e), (b0, e0) in zip(readings, self._at):
            t[0] += b - b0
            t[1] += e - e0
        self._at = [tuple(r) for r in readings]

    def split(self, readings: list[tuple[float, float]]) -> dict:
        """Per phase ``{"traffic_bytes", "energy_j"}`` up to ``readings`` (the open phase included)."""
        out = {p: {"traffic_bytes": int(b), "energy_j": e} for p, (b, e) in self.totals.items()}
        open_ = out[self.phase]
        for (b, e), (b0, e0) in zip(readings, self._at):
            open_["traffic_bytes"] += int(b - b0)
            open_["energy_j"] += e - e0
        return out


def add_splits(*splits: dict | None) -> dict:
    """The sum of several splits (a resumed run's sessions); None and {} count as zero."""
    out = {p: {"traffic_bytes": 0, "energy_j": 0.0} for p in PHASES}
    for sp in splits:
        for p, v in (sp or {}).items():
            out[p]["traffic_bytes"] += v["traffic_bytes"]
            out[p]["energy_j"] += v["energy_j"]
    return out


def split_table(splits: dict[str, dict | None]) -> list[str]:
    """A markdown table: one column per named split (say training, evaluation), a row per phase."""
    named = {k: v for k, v in splits.items() if v}
    if not named:
        return []
    lines = ["| phase | " + " | ".join(named) + " |", "| --- |" + " --- |" * len(named)]
    for p in (*PHASES, "total"):
        if p == "swap" and not any(sp.get(p, _ZERO)["traffic_bytes"] for sp in named.values()):
            continue  # no swap in any of them (and splits written before swaps had no such phase)
        cells = []
        for sp in named.values():
            b = sum(v["traffic_bytes"] for v in sp.values()) if p == "total" else sp.get(p, _ZERO)["traffic_bytes"]
            e = sum(v["energy_j"] for v in sp.values()) if p == "total" else sp.get(p, _ZERO)["energy_j"]
            cells.append(f"{b / 1000:.1f} kB, {e / 1000:.2f} kJ")
        lines.append(f"| {p.replace('_', '-')} | " + " | ".join(cells) + " |")
    return lines


def energy_gaps(unknown: list[str] | None, estimated: dict[str, str] | None) -> list[str]:
    """Lines that say whose energy is estimated, and from what, or unknown: never a silent 0 J."""
    out = []
    if estimated:
        how = {"percentage": "remaining percentage and capacity", "model": "airframe power model"}
        out.append("energy estimated (no energy counter or current in BATTERY_STATUS): "
                   + ", ".join(f"{n} from its {how.get(h, h)}" for n, h in estimated.items()))
    if unknown:
        out.append(f"energy unknown, counted as 0 J (no BATTERY_STATUS came): {', '.join(unknown)}")
    return out
