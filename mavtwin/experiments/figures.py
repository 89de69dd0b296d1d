"""The paper's five figures: each a PNG and the CSV of exactly what it plots."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from mavtwin.experiments.stats import moving_average
from mavtwin.plots import figure, save


def _csv(path: Path, header: list[str], rows) -> None:
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)


def curves(out: Path, name: str, title: str, series: dict[str, list[list[float]]], refs: dict[str, float]) -> list[Path]:
    """Per-slot physical-space sum rate vs training episode: seed mean raw and moving average."""
    fig, ax = figure(7.5, 4.5)
    rows = []
    for label, per_seed in series.items():
        n = min(len(c) for c in per_seed)
        y = np.mean([c[:n] for c in per_seed], axis=0)
        line, = ax.plot(np.arange(1, n + 1), y, lw=0.7, alpha=0.35)
        k = max(3, n // 10)
        ma = moving_average(y, k)
        ax.plot(np.arange(k, n + 1), ma, lw=2, color=line.get_color(), label=f"{label} (moving avg {k})")
        rows += [[label, e + 1, float(y[e]), float(ma[e - k + 1]) if e >= k - 1 else ""] for e in range(n)]
    for label, v in refs.items():
        ax.axhline(v, ls="--" if "bound" in label else ":", lw=1, color="k" if "bound" in label else "tab:red", label=label)
    ax.set_xlabel(f"training episode (each over the batch of worlds; mean of {len(next(iter(series.values())))} seeds)")
    ax.set_ylabel("physical-space sum rate per slot (bit/s/Hz)")
    ax.set_title(title)
    ax.legend(fontsize=7, loc="lower right")
    png, csv_ = save(fig, out / f"{name}.png"), out / f"{name}.csv"
    _csv(csv_, ["series", "episode", "sum_rate_mean_over_seeds", "moving_average"], rows)
    return [png, csv_]


def bars(out: Path, name: str, title: str, items: list[tuple[str, float, float]]) -> list[Path]:
    """Utility per configuration, mean and 95 % interval over seeds."""
    fig, ax = figure(7.5, 4.5)
    labels = [i[0] for i in items]
    ax.bar(range(len(items)), [i[1] for i in items], yerr=[0 if np.isnan(i[2]) else i[2] for i in items], capsize=3,
           color=["tab:gray" if lbl.startswith("all-physical") else "tab:blue" for lbl in labels])
    ax.set_xticks(range(len(items)), labels, rotation=35, ha="right", fontsize=7)
    lo = min(i[1] for i in items)
    ax.set_ylim(lo - 0.1 * abs(lo), max(i[1] for i in items) + 0.05 * abs(lo))
    ax.set_ylabel("network utility U")
    ax.set_title(title)
    png, csv_ = save(fig, out / f"{name}.png"), out / f"{name}.csv"
    _csv(csv_, ["configuration", "utility_mean", "utility_ci95"], items)
    return [png, csv_]


def sweep(out: Path, name: str, title: str, xlabel: str, xs, series: dict[str, list[float]], log_x: bool = True) -> list[Path]:
    """Utility of each strategy against one cost weight."""
    fig, ax = figure(7, 4.5)
    for label, ys in series.items():
        ax.plot(xs, ys, "-o", ms=3, label=label)
    if log_x:
        ax.set_xscale("symlog" if min(xs) < 0 else "log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("network utility U")
    ax.set_title(title)
    ax.legend(fontsize=7)
    png, csv_ = save(fig, out / f"{name}.png"), out / f"{name}.csv"
    _csv(csv_, [xlabel, *series], [[x, *(s[i] for s in series.values())] for i, x in enumerate(xs)])
    return [png, csv_]
