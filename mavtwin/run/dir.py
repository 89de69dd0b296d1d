"""A training run's folder: resolved config, per-episode CSV (flushed as written), checkpoint.

Files: ``config.json`` (the DQNConfig), ``run_config.json`` (the RunConfig: where the
physical UAVs were; a key file's path, never the key), ``episodes.csv`` (the training
basis), ``curve.csv`` (the physical space), ``checkpoint.pt``, ``result.json`` at the end.
"""

from __future__ import annotations

import csv
import json
import os
from dataclasses import asdict
from pathlib import Path

from mavtwin.errors import UserError
from mavtwin.run.provenance import stamp

COLUMNS = ["step", "train_return", "train_basis_return", "epsilon", "traffic_bytes", "energy_j",
           "twin_residual_var", "twin_residual_mean", "twin_theta", "twin_g0_db"]
"""Per episode, in the training basis (physical UAVs in the truth, virtual ones in the twin's
model): transitions so far, the mean return of the batch's episodes as the twin rewarded
them (noisy) and noiseless, epsilon, the MAVLink vehicles' traffic and energy so far (0 with no MAVLink worlds), and,
where physical UAVs report rates, the twin's error over the episode (measured - predicted
rates: variance, in delta's units, and mean) and the channel it predicted with (empty
where nothing was measured)."""
BLANK = {"twin_residual_var", "twin_residual_mean", "twin_theta", "twin_g0_db"}
CURVE = ["step", "physical_R"]
"""The learning curve: transitions so far, and the greedy policy's per-slot sum rate in the
physical space (``agent/physical_curve.py``)."""


class RunDir:
    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    def _write_json(self, name: str, data) -> None:
        tmp = self.path / f".{name}.tmp"
        tmp.write_text(json.dumps(data, indent=2) + "\n")
        os.replace(tmp, self.path / name)

    def _read_json(self, name: str, missing: str) -> dict:
        f = self.path / name
        if not f.exists():
            raise UserError(f"{self.path} {missing}")
        return json.loads(f.read_text())

    HAND_BACK = "hand-back"
    """The operator's word (``mavtwin hand-back RUN_DIR``) that the taken vehicles are the run's again."""

    def hand_back(self) -> Path:
        """Leave the operator's word for the run that trains here; its path."""
        if not (self.path / "config.json").exists():
            raise UserError(f"{self.path} holds no run (no config.json): name the --out folder of the training run")
        f = self.path / self.HAND_BACK
        f.touch()
        return f

    def take_hand_back(self) -> bool:
        """True once per ``hand_back``: the word is taken (removed) as it is read."""
        try:
            (self.path / self.HAND_BACK).unlink()
        except FileNotFoundError:
            return False
        return True

    def check_new(self) -> None:
        """A fresh run must not train into another run's folder (``--resume`` continues one)."""
        if self.path.is_file():
            raise UserError(f"--out {self.path} is a file: name a folder for the run")
        if (self.path / "config.json").exists() or (self.path / "checkpoint.pt").exists():
            raise UserError(f"{self.path} already holds a run: give --resume to continue it, or another --out")

    def write_config(self, cfg, run=None) -> None:
        """The configs, and episodes.csv and curve.csv with their headers (a run that ends no episode still has them)."""
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise UserError(f"cannot make the run directory {self.path}: {exc.strerror}") from None
        self._write_json("config.json", asdict(cfg))
        if run is not None:
            self._write_json("run_config.json", asdict(run))
        if not (self.path / "episodes.csv").exists():
            self.rewrite_episodes([])
        if not (self.path / "curve.csv").exists():
            self.rewrite_curve([])

    def read_config(self) -> dict:
        return self._read_json("config.json", "is not a run directory (no config.json)")

    def rewrite_episodes(self, rows: list[dict]) -> None:
        """After a resume, the CSV is rebuilt from the checkpoint's history (no duplicates)."""
        tmp = self.path / ".episodes.csv.tmp"
        with tmp.open("w", newline="") as f:
            w = csv.DictWriter(f, COLUMNS)
            w.writeheader()
            w.writerows({k: r.get(k, "" if k in BLANK else 0) for k in COLUMNS} for r in rows)
        os.replace(tmp, self.path / "episodes.csv")

    def append_episode(self, row: dict) -> None:
        self._append("episodes.csv", COLUMNS, {k: row.get(k, "" if k in BLANK else 0) for k in COLUMNS})

    def rewrite_curve(self, points: list[dict]) -> None:
        tmp = self.path / ".curve.csv.tmp"
        with tmp.open("w", newline="") as f:
            w = csv.DictWriter(f, CURVE)
            w.writeheader()
            w.writerows({k: p[k] for k in CURVE} for p in points)
        os.replace(tmp, self.path / "curve.csv")

    def append_curve(self, point: dict) -> None:
        self._append("curve.csv", CURVE, {k: point[k] for k in CURVE})

    def _append(self, name: str, columns: list[str], row: dict) -> None:
        f = self.path / name
        new = not f.exists()
        with f.open("a", newline="") as fh:
            w = csv.DictWriter(fh, columns)
            if new:
                w.writeheader()
            w.writerow(row)
            fh.flush()

    def new_evaluation_dir(self) -> Path:
        """A fresh ``tlog/evaluate-NNN`` for one evaluation's logs: the first number not taken,
        made here (so two evaluations never share one, and none appends to an earlier one)."""
        base = self.path / "tlog"
        base.mkdir(parents=True, exist_ok=True)
        n = 1 + max((int(p.name[9:]) for p in base.glob("evaluate-[0-9][0-9][0-9]") if p.name[9:].isdigit()), default=0)
        while True:
            d = base / f"evaluate-{n:03d}"
            try:
                d.mkdir()
                return d
            except FileExistsError:
                n += 1

    def read_result(self) -> dict:
        return self._read_json("result.json", "has no result.json: train it to the end (or --resume it) first")

    def write_result(self, result: dict) -> None:
        self._write_json("result.json", {**stamp(), **result})  # the code and machine that trained it
