"""The scenario figures kept on disk: the same figures from a second process, a new key for a
changed scenario, a damaged file recomputed, and nothing written where it is off."""

import json
import os
import subprocess
import sys
from pathlib import Path

from mavtwin.evaluation.reference import reference_figures
from mavtwin.model import baseline_table, baselines, disk_cache, episode_bound, trajectory_plan
from mavtwin.model.scenario import load

TINY = 'base = "paper"\n[users]\ncount = 6\n[area]\nwidth_m = 40.0\nheight_m = 40.0\n[episode]\nslots = 12\n'
"""A scenario whose figures take a second, not tens of them."""


def forget():
    """Empty the in-process caches, so the next ask goes to the disk."""
    for fn in (baselines.best_placement, baseline_table.named_baselines, episode_bound.episode_bound, trajectory_plan.plan):
        fn.cache_clear()


def tiny_scenario(tmp_path, monkeypatch) -> tuple[Path, Path]:
    """(the cache folder, a tiny scenario file), with the in-process caches empty."""
    cache = tmp_path / "cache"
    monkeypatch.setenv("MAVTWIN_CACHE_DIR", str(cache))
    f = tmp_path / "tiny.toml"
    f.write_text(TINY)
    forget()
    return cache, f


def test_a_second_process_reads_the_same_figures_and_a_damaged_file_is_recomputed(tmp_path, monkeypatch):
    cache, f = tiny_scenario(tmp_path, monkeypatch)
    first = reference_figures(load(str(f)))
    files = sorted((cache / "reference").glob("*.pkl"))
    assert {p.name.split("-")[0] for p in files} >= {"best_placement", "named_baselines", "episode_bound", "plan"}
    assert not list((cache / "reference").glob("*.tmp"))  # written whole
    stamps = {p: p.stat().st_mtime_ns for p in files}
    r = subprocess.run([sys.executable, "-m", "mavtwin", "scenario", "--json", "--scenario", str(f)], capture_output=True,
                       text=True, timeout=120, env={**os.environ, "MAVTWIN_CACHE_DIR": str(cache)})
    assert r.returncode == 0, r.stderr
    other = json.loads(r.stdout)
    assert other["static_bound_per_slot"] == first["static_bound_per_slot"] and other["baselines"] == first["baselines"]
    assert other["episode_upper_bound"] == first["episode_upper_bound"]
    assert {p: p.stat().st_mtime_ns for p in files} == stamps  # read back, not recomputed
    for p in files:
        p.write_bytes(b"not a pickle")
    forget()
    assert reference_figures(load(str(f))) == first  # recomputed, and put right
    assert all(p.read_bytes() != b"not a pickle" for p in files)
    forget()


def test_a_changed_scenario_is_a_new_key_and_off_writes_nothing(tmp_path, monkeypatch):
    cache, f = tiny_scenario(tmp_path, monkeypatch)
    baselines.best_placement(load(str(f)))
    before = set((cache / "reference").glob("*.pkl"))
    f.write_text(TINY.replace("count = 6", "count = 7"))
    forget()
    baselines.best_placement(load(str(f)))
    assert len(set((cache / "reference").glob("*.pkl")) - before) == 1
    assert disk_cache._token(load(str(f))) != disk_cache._token(load("paper"))
    monkeypatch.setenv("MAVTWIN_CACHE_DIR", "off")
    assert disk_cache.cache_dir() is None
    f.write_text(TINY.replace("count = 6", "count = 8"))
    forget()
    baselines.best_placement(load(str(f)))
    assert len(list((cache / "reference").glob("*.pkl"))) == 2  # nothing more written
    forget()
