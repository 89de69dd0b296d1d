"""Where the users stand (``sim_vehicles/wire/user_layout.py``): the twin and the world behind
the wire place them by one rule, from a scenario's ``[users]`` table: uniform (today's layout,
to the bit), seeded hotspots, or a file of positions; and every bad value is one line that
names the key and, in a file, the row."""

from __future__ import annotations

import numpy as np
import pytest

from mavtwin.model.scenario import ScenarioError, load
from mavtwin.oracle.truth import truth_of
from sim_vehicles.wire.user_layout import hotspots, uniform


def _scenario(tmp_path, users: str, csv: str | None = None, world: bool = True):
    if csv is not None:
        (tmp_path / "users.csv").write_text(csv)
    extra = '\n[twin]\nphysical_rates = "reported"\n\n[world]\nshadowing_db = 4.0\n' if world else ""
    path = tmp_path / "mine.toml"
    path.write_text(f'base = "paper"\n\n[users]\n{users}\n{extra}')
    return path


def test_the_uniform_layout_is_todays_to_the_bit_on_both_sides():
    sc = load("paper-shadowed")
    want = np.random.default_rng(sc.users.seed).uniform((0.0, 0.0), sc.size_m, size=(sc.users.count, 2))
    assert np.array_equal(sc.user_xy(), want) and np.array_equal(uniform(100, 0, sc.size_m), want)
    assert np.array_equal(truth_of(sc).users, want)


def test_users_from_a_file_are_the_files_rows_on_both_sides(tmp_path):
    rows = [(10.0, 20.0), (199.5, 0.0), (100.25, 150.0)]
    path = _scenario(tmp_path, 'positions = "users.csv"', "x_m,y_m,weight\n" + "".join(f"{x},{y},1\n" for x, y in rows))
    sc = load(path)
    assert sc.users.count == 3 and np.array_equal(sc.user_xy(), np.array(rows))
    assert np.array_equal(truth_of(sc).users, np.array(rows))  # the world behind the wire reads the same file


def test_hotspots_are_seeded_inside_the_area_clustered_and_the_same_on_both_sides(tmp_path):
    sc = load(_scenario(tmp_path, 'layout = "hotspots"\nhotspots = 3\nspread_m = 10.0\nseed = 4'))
    xy = sc.user_xy()
    assert xy.shape == (100, 2) and (xy >= 0).all() and (xy <= np.array(sc.size_m)).all()
    assert np.array_equal(xy, hotspots(100, 4, sc.size_m, 3, 10.0)) and not np.array_equal(xy, hotspots(100, 5, sc.size_m, 3, 10.0))
    assert np.array_equal(truth_of(sc).users, xy)

    def nearest_other(p):  # users' mean distance to their nearest neighbour: tight clusters against the uniform spread
        d = np.linalg.norm(p[:, None] - p[None], axis=-1) + np.eye(len(p)) * 1e9
        return d.min(1).mean()

    assert nearest_other(xy) < 0.5 * nearest_other(uniform(100, 4, sc.size_m))
    spread = hotspots(100, 4, sc.size_m, 3, 10.0, share_uniform=1.0)
    assert nearest_other(spread) > 0.5 * nearest_other(uniform(100, 4, sc.size_m))


@pytest.mark.parametrize("users, csv, why", [
    ('positions = "absent.csv"', None, "users.positions: cannot read"),
    ('positions = "users.csv"', "x,y\n1,2\n", "first row must name the columns x_m,y_m"),
    ('positions = "users.csv"', "x_m,y_m,speed\n1,2,3\n", "columns x_m,y_m,speed"),
    ('positions = "users.csv"', "x_m,y_m\n1,2\n3,abc\n", "row 3, y_m: 'abc' is not a number"),
    ('positions = "users.csv"', "x_m,y_m\nnan,2\n", "row 2, x_m: nan is not finite"),
    ('positions = "users.csv"', "x_m,y_m\n1,2\n250,2\n", "row 3: (250, 2) m lies outside the area"),
    ('positions = "users.csv"', "x_m,y_m,weight\n1,2,0\n", "row 2, weight: 0 must be > 0"),
    ('positions = "users.csv"', "x_m,y_m,weight\n1,2,-1\n", "row 2, weight: -1 must be > 0"),
    ('positions = "users.csv"', "x_m,y_m,weight\n1,2,nan\n", "row 2, weight: nan is not finite"),
    ('positions = "users.csv"', "x_m,y_m\n1,2,3\n", "row 2: 3 values where the header has 2"),
    ('positions = "users.csv"', "x_m,y_m\n", "no users"),
    ('positions = "users.csv"\nlayout = "hotspots"', "x_m,y_m\n1,2\n", "a users file is its own layout"),
    ('layout = "rings"', None, "users.layout: must be one of"),
    ('layout = "hotspots"\nspread_m = 5.0', None, "users.hotspots: must be in [1, users.count]"),
    ('layout = "hotspots"\nhotspots = 2', None, "users.spread_m: must be positive"),
    ('hotspots = 2\nspread_m = 3.0', None, "only layout 'hotspots' takes"),
    ('layout = "hotspots"\nhotspots = 2\nspread_m = 3.0\nshare_uniform = 1.5', None, "users.share_uniform: must be in [0, 1]"),
])
def test_a_bad_users_table_or_file_is_one_line_that_names_the_key_and_row(tmp_path, users, csv, why):
    path = _scenario(tmp_path, users, csv, world=False)
    with pytest.raises(ScenarioError) as err:
        load(path)
    assert why in str(err.value) and "\n" not in str(err.value)


def test_the_guides_annotated_scenario_loads_as_written_on_both_sides(tmp_path):
    """docs/guides/your-scenario.md's scenario, beside the shipped users file, as a user copies them."""
    import re
    import shutil
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    text = (root / "docs" / "guides" / "your-scenario.md").read_text()
    (tmp_path / "my-area.toml").write_text(re.search(r"```toml\n(.*?)```", text, re.S).group(1))
    shutil.copy(root / "mavtwin" / "scenarios" / "users-example.csv", tmp_path)
    sc = load(tmp_path / "my-area.toml")
    assert sc.users.count == 24 and sc.has_world and sc.twin.report_format == "compact"
    assert np.array_equal(truth_of(sc).users, sc.user_xy())
