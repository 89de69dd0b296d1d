"""The model-based planners: greedy and receding-horizon beam search on the noiseless model."""

import numpy as np
import pytest

from mavtwin.errors import ConfigError
from mavtwin.model import channel, motion
from mavtwin.model.baseline_table import named_baselines
from mavtwin.model.baselines import episode_return
from mavtwin.model.planners import Beam, Greedy, _Model
from mavtwin.model.scenario import load

SMALL = load("paper").replace(users__count=30, episode__slots=12)


def _next_value(sc, xy, heads):
    nxt = motion.move(xy, heads, sc.step_m, (sc.area.width_m, sc.area.height_m))
    return float(channel.sum_rate_noiseless(nxt, sc.user_xy(), sc.uavs.height_m, sc.channel))


def test_greedy_takes_the_best_of_all_joint_headings_at_m4():
    rng = np.random.default_rng(3)
    g = Greedy(SMALL)
    for _ in range(5):
        xy = rng.uniform(0, 200, (4, 2))
        best = max(_next_value(SMALL, xy, motion.decode(a, 4)) for a in range(256))
        assert _next_value(SMALL, xy, g.headings(xy)) == pytest.approx(best, rel=1e-12)


def test_coordinate_ascent_past_m4_ends_where_no_single_uav_gains():
    sc = SMALL.replace(uavs__count=8)
    assert _Model(sc).joint is None  # 4^8 joint headings are not listed
    xy = np.random.default_rng(1).uniform(0, 200, (8, 2))
    h = Greedy(sc).headings(xy)
    v = _next_value(sc, xy, h)
    for j in range(8):
        for k in range(4):
            alt = h.copy()
            alt[j] = k
            assert _next_value(sc, xy, alt) <= v + 1e-9


def test_beam_of_horizon_one_is_greedy_and_longer_horizons_plan_ahead():
    greedy = episode_return(SMALL, Greedy(SMALL))
    assert episode_return(SMALL, Beam(SMALL, horizon=1, beam=4)) == pytest.approx(greedy, rel=1e-12)
    # not a theorem (the beam may prune greedy's path), but what this scenario shows
    assert episode_return(SMALL, Beam(SMALL, horizon=3, beam=16)) >= greedy - 1e-9


def test_beam_arguments_are_checked():
    with pytest.raises(ConfigError, match="horizon and beam"):
        Beam(SMALL, horizon=0)


def test_named_baselines_lists_the_planners_beside_the_heuristic():
    b = named_baselines(SMALL, 2, 4)
    assert list(b) == ["heuristic", "greedy", "beam (horizon 2, beam 4)", "trajectory (best response)"]
    assert all(0 < v for v in b.values())


@pytest.mark.parametrize("m", [4, 8])
def test_child_values_are_the_model_values_of_the_moved_fleets(m):
    """The beam's shortcut (each UAV's 4 moves, then each child's nearest) gives the very floats
    of moving every child and evaluating it, clipped walls included."""
    md = _Model(SMALL.replace(uavs__count=m))
    rng = np.random.default_rng(m)
    xy = rng.uniform(-5, 205, (3, m, 2)).clip(0, 200)
    kids = rng.integers(0, 4, (3, 40, m))
    assert np.array_equal(md.child_values(xy, kids), md.value(md.move(xy[:, None], kids)))
