"""The scenario figures kept on disk: the same figures from a second process, a new key for a
changed scenario or code, a damaged file recomputed, and nothing written where it is off."""

import json
import os
import subprocess
import sys

from mavtwin.model import disk_cache
from mavtwin.model.scenario import load


SMALL = 'base = "paper"\n[users]\ncount = 20\n[area]\nwidth_m = 80.0\nheight_m = 80.0\n'
"""A scenario whose figures take seconds, not tens of them."""


def scenario_json(cache, *args):
    r = subprocess.run([sys.executable, "-m", "mavtwin", "scenario", "--json", *args], capture_output=True, text=True, timeout=300,
                       env={**os.environ, "MAVTWIN_CACHE_DIR": str(cache)})
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def test_a_second_process_reads_the_same_figures_and_a_damaged_file_is_recomputed(tmp_path):
    cache = tmp_path / "cache"
    small = tmp_path / "small.toml"
    small.write_text(SMALL)
    first = scenario_json(cache, "--scenario", str(small))
    files = sorted((cache / "reference").glob("*.pkl"))
    assert {f.name.split("-")[0] for f in files} >= {"best_placement", "named_baselines", "episode_bound", "plan"}
    assert not list((cache / "reference").glob("*.tmp"))  # written whole
    stamps = {f: f.stat().st_mtime_ns for f in files}
    assert scenario_json(cache, "--scenario", str(small)) == first  # read back, not recomputed
    assert {f: f.stat().st_mtime_ns for f in files} == stamps
    for f in files:
        f.write_bytes(b"not a pickle")
    assert scenario_json(cache, "--scenario", str(small)) == first  # recomputed, and put right
    assert all(f.read_bytes() != b"not a pickle" for f in files)


def test_a_changed_scenario_is_a_new_key_and_off_writes_nothing(tmp_path, monkeypatch):
    f = tmp_path / "mine.toml"
    f.write_text(SMALL)
    cache = tmp_path / "cache"
    scenario_json(cache, "--scenario", str(f))
    before = set((cache / "reference").glob("*.pkl"))
    f.write_text(SMALL.replace("count = 20", "count = 21"))
    scenario_json(cache, "--scenario", str(f))
    assert set((cache / "reference").glob("*.pkl")) > before
    sc = load(str(f))
    assert disk_cache._token(sc) != disk_cache._token(load("paper"))
    monkeypatch.setenv("MAVTWIN_CACHE_DIR", "off")
    assert disk_cache.cache_dir() is None
    off = tmp_path / "off"
    r = subprocess.run([sys.executable, "-m", "mavtwin", "scenario", "--json", "--scenario", str(f)], capture_output=True, text=True,
                       timeout=300, env={**os.environ, "MAVTWIN_CACHE_DIR": "off", "HOME": str(off), "XDG_CACHE_HOME": str(off)})
    assert r.returncode == 0 and not off.exists()
