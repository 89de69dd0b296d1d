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


def moving_average(x, k: int) -> np.ndarray:
    """The mean of each ``k`` consecutive points (``k`` clipped to [1, len(x)]): a curve's smoothing."""
    x = np.asarray(x, dtype=float)
    k = max(1, min(k, len(x)))
    return np.convolve(x, np.ones(k) / k, mode="valid")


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
    """``tracks``: label -> (T, 2) positions in the scenario plane, metres. ``stars``: each
    track's static-optimum position (one per track, in order), drawn in the track's colour
    and joined to where the track ends. The hangar, each start (circle) and end (square) are
    marked, and the axes have a margin, so paths along an edge of the area stay visible."""
    users = sc.user_xy()
    w, h = sc.area.width_m, sc.area.height_m
    fig, ax = figure(6.2, 5.5)
    ax.scatter(users[:, 0], users[:, 1], s=10, c="0.6", label="users", zorder=1)
    hangar = sc.hangar
    ax.scatter(*hangar, marker="s", s=90, facecolors="none", edgecolors="k", lw=1.5, label="hangar", zorder=4)
    for j, (label, xy) in enumerate(tracks.items()):
        colour = f"C{j % 10}"
        ax.plot(xy[:, 0], xy[:, 1], style, ms=2, lw=1, color=colour, label=label, zorder=2)
        ax.plot(*xy[0], "o", ms=6, mfc="white", mec=colour, mew=1.5, zorder=3)
        ax.plot(*xy[-1], "s", ms=6, color=colour, zorder=3)
        if stars is not None and j < len(stars):
            ax.plot([xy[-1, 0], stars[j, 0]], [xy[-1, 1], stars[j, 1]], ":", color=colour, lw=1, zorder=2)
            ax.scatter(*stars[j], marker="*", s=160, color=colour, edgecolors="k", lw=0.6, zorder=5)
    # legend-only entries for the marks
    ax.plot([], [], "o", ms=6, mfc="white", mec="k", label="start")
    ax.plot([], [], "s", ms=6, color="k", label="end")
    if stars is not None:
        ax.scatter([], [], marker="*", s=160, color="w", edgecolors="k", label="its matched static optimum (dotted: how far off)")
    pad = 0.04 * max(w, h)
    ax.set_xlim(-pad, w + pad)
    ax.set_ylim(-pad, h + pad)
    ax.add_patch(plt.Rectangle((0, 0), w, h, fill=False, ls="--", lw=0.8, ec="0.4"))  # the area's edge
    ax.set_aspect("equal")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    legend_outside(ax)
    ax.set_title(title)
    return save(fig, path)
