"""How many CPU threads torch's intra-op pool may use while a run trains.

Why pin it: torch's default pool is as large as the machine, and the trainer's tensors are
small (batch 256, width 256), so extra threads mostly wait on each other; two runs side by
side, or a run beside its own lockstep fleet, then oversubscribe the cores. The default (1)
and its measurements are in docs/speed.md ("Threads").
"""

from __future__ import annotations

import contextlib
import os

from mavtwin.errors import ConfigError


def _default() -> int:
    raw = os.environ.get("MAVTWIN_THREADS", "1")
    if not raw.isdigit() or not 1 <= int(raw) <= 1024:
        raise ConfigError(f"MAVTWIN_THREADS={raw!r}: must be a whole number in [1, 1024]")
    return int(raw)


DEFAULT_THREADS = _default()


@contextlib.contextmanager
def torch_threads(n: int):
    """torch.set_num_threads(n) for the block, the earlier count restored after it."""
    import torch  # here: the config reads DEFAULT_THREADS, and a command that trains nothing loads no torch
    before = torch.get_num_threads()
    torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(before)
