"""Every drawing's one home: matplotlib set up for files (no display on a training box), a
figure and its saving, and the user map with flown tracks that the run report and replay share.
The run report (``evaluation/report.py``), replay (``tlog/replay.py``) and the paper's figures
(``experiments/figures.py``) draw through it."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

DPI = 120


def figure(width: float, height: float, rows: int = 1):
    """A new figure and its axes (a column of ``rows`` sharing x when more than one)."""
    if rows == 1:
        return plt.subplots(figsize=(width, height))
    return plt.subplots(rows, 1, figsize=(width, height), sharex=True)


def legend_outside(ax, **kw) -> None:
    """The legend beside the axes, off the data."""
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, **kw)


def save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=DPI, bbox_inches="tight")  # keeps a legend placed outside the axes
    plt.close(fig)
    return path


def user_map(path: Path, sc, tracks: dict[str, np.ndarray], title: str, stars: np.ndarray | None = None,
             style: str = "-") -> Path:
    """``tracks``: label -> (T, 2) positions in the scenario plane, metres."""
    users = sc.user_xy()
    fig, ax = figure(5.5, 5.5)
    ax.scatter(users[:, 0], users[:, 1], s=10, c="0.6", label="users")
    for label, xy in tracks.items():
        ax.plot(xy[:, 0], xy[:, 1], style, ms=2, lw=1, label=label)
    if stars is not None:
        ax.scatter(stars[:, 0], stars[:, 1], marker="*", s=120, c="k", label="static optimum")
        ax.set_xlim(0, sc.area.width_m)
        ax.set_ylim(0, sc.area.height_m)
    ax.set_aspect("equal")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title(title)
    return save(fig, path)
