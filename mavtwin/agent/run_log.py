"""The training log: episodes.csv, TensorBoard scalars and the progress display, in one place.

Tags: ``charts/physical_R`` (the learning curve: the greedy policy's per-slot sum rate in
the physical space, or its objective's where the scenario sets a weighted or fair one: the
progress line then says J), and in the training basis ``charts/train_return`` (the twin's noisy
reward) and ``charts/train_basis_return`` (noiseless; physical UAVs in the truth, virtual
ones in the twin's model); ``charts/epsilon``, ``costs/traffic_kB``, ``costs/energy_kJ``,
``losses/td_loss``, and where physical UAVs report rates ``twin/residual_var`` and
``twin/theta``. The progress display is a
tqdm bar on a terminal; elsewhere (CI logs, files) it degrades to a plain line at every
tenth of the run, so no carriage returns pile up into one huge line.
"""

from __future__ import annotations

import sys
import time
from typing import Callable

import numpy as np

from mavtwin.run.dir import RunDir
from mavtwin.run.tb_events import EventWriter


class Progress:
    def __init__(self, total: int, mavlink: bool, stream=None, slots: int = 1, what: str = "R") -> None:
        self.total, self.mavlink, self.slots = total, mavlink, slots
        self.what = what
        """What the returns are of: R, the sum rate, or J, a weighted or fair objective."""
        self.stream = stream or sys.stderr
        self.t0 = time.monotonic()
        self.bar = None
        self.next_line = 0.1
        self.last: dict | None = None
        self.physical_R: float | None = None
        """The learning curve's last point (the physical space), per slot."""
        if self.stream.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, file=self.stream, unit="tr", unit_scale=True, dynamic_ncols=True, leave=True)

    def _fields(self, row: dict) -> str:
        sync = f" sync {row['traffic_bytes'] / 1000:.1f} kB" if self.mavlink else ""
        phys = f"physical {self.what} {self.physical_R:.1f}/slot, " if self.physical_R is not None else ""
        return f"{phys}train-basis {self.what} {row['train_basis_return'] / self.slots:.1f}/slot eps {row['epsilon']:.2f}{sync}"

    def episode(self, row: dict) -> None:
        self.last = row
        if self.bar is not None:
            self.bar.update(min(row["step"], self.total) - self.bar.n)
            self.bar.set_postfix_str(self._fields(row), refresh=False)
            return
        done = row["step"] / self.total
        if done + 1e-9 >= self.next_line or row["step"] >= self.total:
            self.next_line = (int(done * 10 + 1e-9) + 1) / 10
            print(f"train: {row['step']}/{self.total} ({100 * min(done, 1):.0f} %) {self._fields(row)} "
                  f"{time.monotonic() - self.t0:.1f} s", file=self.stream, flush=True)

    def note(self, text: str) -> None:
        if self.bar is not None:
            self.bar.write(text)  # above the bar, which stays whole
        else:
            print(text, file=self.stream, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        elif self.last is not None:
            print(f"train: done at {self.last['step']}/{self.total}, last episode {self._fields(self.last)} "
                  f"{time.monotonic() - self.t0:.1f} s", file=self.stream, flush=True)


class RunLog:
    """``episode(row, losses)`` at every episode end; ``note(text)`` for one-line notices."""

    def __init__(self, run: RunDir | None, total: int, mavlink: bool, progress: bool = False,
                 on_episode: Callable[[dict], None] | None = None, slots: int = 1, what: str = "R") -> None:
        self.run = run
        self.tb = EventWriter(run.path) if run is not None else None
        self.progress = Progress(total, mavlink, slots=slots, what=what) if progress else None
        self.on_episode = on_episode

    def episode(self, row: dict, losses: list[float]) -> None:
        if self.run is not None:
            self.run.append_episode(row)
            self.tb.scalars(row["step"], {
                "charts/train_return": row["train_return"],
                "charts/train_basis_return": row["train_basis_return"],
                "charts/epsilon": row["epsilon"],
                "costs/traffic_kB": row["traffic_bytes"] / 1000,
                "costs/energy_kJ": row["energy_j"] / 1000,
                **({"losses/td_loss": float(np.mean(losses))} if losses else {}),
                **({"twin/residual_var": row["twin_residual_var"], "twin/theta": row["twin_theta"]} if "twin_residual_var" in row else {}),
            })
        if self.progress is not None:
            self.progress.episode(row)
        if self.on_episode is not None:
            self.on_episode(row)

    def curve(self, point: dict) -> None:
        """A point of the learning curve (the physical space)."""
        if self.run is not None:
            self.run.append_curve(point)
            self.tb.scalars(point["step"], {"charts/physical_R": point["physical_R"]})
        if self.progress is not None:
            self.progress.physical_R = point["physical_R"]

    def note(self, text: str) -> None:
        if self.progress is not None:
            self.progress.note(text)

    def close(self) -> None:
        if self.tb is not None:
            self.tb.close()
        if self.progress is not None:
            self.progress.close()
