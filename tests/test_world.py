"""The world behind the wire: the truth's loader and maps, the oracle that judges in it,
and the line the twin never crosses."""

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from conftest import write_world

from mavtwin.errors import ConfigError
from mavtwin.model import channel
from mavtwin.model.scenario import ScenarioError, load, packaged_dir
from mavtwin.oracle.truth import truth_of
from mavtwin.twin.launch import free_udp_range
from sim_vehicles.world import WorldError, load_world
from sim_vehicles.world.maps import Grid, crosses, shadowing
from sim_vehicles.world.spec import Blocker, Shared, WorldFile, WorldSpec, parse_world
from sim_vehicles.world.truth import World

ROOT = Path(__file__).resolve().parents[1]


def world(spec: WorldSpec) -> World:
    return World.of(WorldFile("probe", spec, Shared()))


def test_a_world_without_departure_is_the_twins_model_to_the_bit():
    sc = load("paper")
    xy = np.random.default_rng(3).uniform(0, 200, (9, 4, 2))
    w = load_world("paper", packaged_dir())
    assert w.loss_db is None
    assert np.array_equal(w.rates(xy), channel.rates(xy, sc.user_xy(), sc.uavs.height_m, sc.channel))
    assert np.array_equal(w.users, sc.user_xy())


def test_shadowing_has_the_asked_spread_and_correlation():
    grid = Grid.over((400.0, 400.0), 4.0)
    f = shadowing(40, grid, 30.0, np.random.default_rng(5))
    assert abs(f.std() - 1.0) < 0.1
    for lag_cells in (5, 10, 20):  # exp(-d / 30 m) at 20, 40, 80 m
        c = np.mean(f[:, :, :-lag_cells] * f[:, :, lag_cells:]) / f.var()
        assert abs(c - np.exp(-4.0 * lag_cells / 30.0)) < 0.08, (lag_cells, c)


def test_a_blocker_takes_its_loss_off_exactly_the_links_that_cross_it():
    b = Blocker(40.0, 40.0, 60.0, 60.0, 20.0)
    users = np.array([[50.0, 10.0], [10.0, 10.0]])
    pts = np.array([[50.0, 90.0], [90.0, 10.0], [50.0, 50.0], [90.0, 90.0]])
    hit = crosses(users, pts, b)
    # user 0, below the block: through it to the north, beside it to the east, into it, past it
    # to the north-east; user 1, south-west of it: only into it and across it on the diagonal
    assert hit.tolist() == [[True, False, True, False], [False, False, True, True]]
    w = world(WorldSpec(blockers=(b,)))
    r = w.rates(np.array([[[10.0, 90.0]]]))  # over users' heads: only some links cross
    free = world(WorldSpec()).rates(np.array([[[10.0, 90.0]]]))
    assert np.all(r <= free) and np.any(r < free)


@pytest.mark.parametrize("body, field", [
    ("shadowing_db = -1", "world.shadowing_db"),
    ("theta = 0", "world.theta"),
    ("correlation_m = nan", "world.correlation_m"),
    ("seed = 1.5", "world.seed"),
    ("user_gain_db = [1.0, 2.0]", "world.user_gain_db"),
    ("colour = 3", "world.colour"),
    ("[[world.blockers]]\nxy_m = [10, 10, 5, 20]\nloss_db = 10", "world.blockers[0].xy_m"),
    ("[[world.blockers]]\nxy_m = [10, 10, 15, 20]", "world.blockers[0].loss_db"),
])
def test_bad_world_values_give_one_line_errors_naming_the_field(tmp_path, body, field):
    f = write_world(tmp_path, body)
    load(f)  # the twin's side never reads [world]: it loads
    with pytest.raises(WorldError) as e:
        load_world(f, packaged_dir())
    assert str(e.value).startswith(field) and "\n" not in str(e.value)


def test_a_world_the_twin_could_never_see_is_refused(tmp_path):
    f = write_world(tmp_path, "shadowing_db = 4", twin="delta = 0.8")
    with pytest.raises(ScenarioError, match="twin.physical_rates"):
        load(f)


def test_the_simulator_cli_refuses_a_bad_world_in_one_line(tmp_path):
    f = write_world(tmp_path, "shadowing_db = 99")
    out = subprocess.run([sys.executable, "-m", "sim_vehicles", "--world", str(f), "--count", "1",
                          "--base-port", str(free_udp_range(1))], capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == ["sim-vehicles: error: world.shadowing_db: must be in [0, 40], got 99"]


def test_the_twins_model_side_may_not_import_the_world():
    from test_architecture import rules

    table = rules()
    for pkg in ("mavtwin.model", "mavtwin.link", "mavtwin.twin", "mavtwin.planner", "mavtwin.agent"):
        assert "sim_vehicles.world" not in table[pkg], pkg
    assert "sim_vehicles.world" in table["mavtwin.oracle"] and "mavtwin.oracle" in table["mavtwin.envs"]  # the in-process stand-in


def test_a_mavlink_only_run_never_loads_the_worlds_truth():
    probe = textwrap.dedent("""
        import sys
        from mavtwin.agent.dqn import DQNConfig, train
        from mavtwin.model.scenario import load
        sc = load("paper-shadowed")
        assert sc.has_world and not hasattr(sc, "world")
        r = train(DQNConfig(scenario="paper-shadowed", physical=1, steps=100, n_envs=2, mavlink_worlds=2,
                            learning_starts=32, batch_size=32, select_every=0, curve_every=0))
        print(r.history[-1]["twin_residual_var"] > 0, sorted(m for m in sys.modules if m.startswith("sim_vehicles.world")))
    """)
    # the physical-space score after training and the learning curve are the oracle's, in-process (the world's):
    # cut them off here (curve_every=0 above), so what is left is training on the twin's side
    probe = probe.replace("from mavtwin.agent.dqn import", "import mavtwin.agent.trainer as d; d.physical_return = lambda *a, **k: 0.0\n"
                                                            "from mavtwin.agent.dqn import")
    probe = probe.replace("import sys\n", "import sys\nimport mavtwin.oracle.truth as t; t.bound_return = lambda sc: 1.0\n")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert out.returncode == 0, out.stderr[-3000:]
    assert out.stdout.strip().splitlines()[-1] == "True []"


def test_a_scenario_built_in_code_cannot_launch_a_world():
    sc = load("paper-shadowed")
    from dataclasses import replace

    with pytest.raises(ConfigError, match="built in code"):
        truth_of(replace(sc, source=None))


def test_parse_world_defaults_are_no_departure():
    spec = parse_world({}, 100)
    assert spec == WorldSpec() and world(spec).loss_db is None


def test_the_oracle_judges_every_planner_in_the_world_and_bounds_them(tmp_path):
    f = tmp_path / "small.toml"
    f.write_text('base = "paper"\n[area]\nwidth_m = 40.0\nheight_m = 32.0\n[uavs]\ncount = 2\n[users]\ncount = 9\nseed = 5\n'
                 '[episode]\nslots = 12\n[twin]\nphysical_rates = "reported"\n[world]\nshadowing_db = 8.0\ncorrelation_m = 10.0\n'
                 'theta = 2.4\n[[world.blockers]]\nxy_m = [10.0, 10.0, 20.0, 20.0]\nloss_db = 20.0\n')
    sc = load(f)
    from mavtwin.model.baseline_table import named_baselines
    from mavtwin.model.baselines import FlyToPlacement, episode_return
    from mavtwin.oracle.truth import world_baselines, world_placement

    wb = world_baselines(sc)
    assert wb["planned"] == named_baselines(sc)
    w = truth_of(sc)
    assert wb["measured"]["heuristic"] == episode_return(sc, FlyToPlacement(sc), w.rates)
    assert wb["measured"]["heuristic"] != wb["planned"]["heuristic"]  # the world is not the model
    returns = [*wb["measured"].values(), wb["trajectory_on_truth"]]
    # the episode bound is proven for any rates: no policy beats it, nor the static bound x slots
    assert max(returns) <= wb["episode_upper_bound"] * (1 + 1e-9) <= wb["bound_return"] * (1 + 1e-9)
    assert wb["bound_return"] == world_placement(sc).sum_rate * sc.episode.slots
    assert wb["value_of_truth"] == wb["trajectory_on_truth"] / wb["measured"]["trajectory (best response)"] - 1


@pytest.mark.slow
@pytest.mark.parametrize("name, least", [("paper-shadowed", 0.02), ("paper-urban", 0.02)])
def test_each_shipped_world_is_worth_knowing(name, least):
    """The sizing rule: knowing the truth is worth at least 2 % to the trajectory planner."""
    out = subprocess.run([sys.executable, "-m", "mavtwin", "scenario", "--scenario", name, "--json"], capture_output=True,
                         text=True, timeout=600, cwd=ROOT)
    import json

    assert out.returncode == 0, out.stderr
    world = json.loads(out.stdout)["true_world"]
    assert world["value_of_truth"] >= least


def test_the_worlds_defaults_for_shared_sections_are_the_twins():
    """The world cannot import the twin's dataclasses (it lives behind the wire), so it keeps
    its own defaults for what a file leaves out: they must be the twin's."""
    from mavtwin.model.scenario import Area, Channel, Uavs, Users

    d, ch = Shared(), Channel()
    assert (d.users, d.users_seed) == (Users().count, Users().seed)
    assert d.size_m == (Area().width_m, Area().height_m)
    assert (d.hangar_xy_m, d.height_m) == (Uavs().hangar_xy_m, Uavs().height_m)
    assert all(getattr(d, k) == getattr(ch, k) for k in ("bandwidth_hz", "g0_db", "l0_m", "theta", "power_w", "noise_dbm_per_hz"))


@pytest.mark.slow
def test_the_world_experiment_end_to_end_and_resumed(tmp_path):
    """reproduce --quick --only world: every table, every run kept, and a second call trains nothing."""
    out = tmp_path / "w"
    cmd = [sys.executable, "-m", "mavtwin", "reproduce", "--quick", "--only", "world", "--scenario", "paper-urban", "--out", str(out)]
    first = subprocess.run(cmd, capture_output=True, text=True, timeout=900, cwd=ROOT)
    assert first.returncode == 0, first.stderr[-3000:]
    text = (out / "world.md").read_text()
    for section in ("## Is a physical UAV worth flying?", "## Does calibration help?", "## Learning from measurements"):
        assert section in text
    assert len([ln for ln in text.splitlines() if ln.startswith("| ") and ln[2].isdigit()]) == 5 + 3  # K = 0..4, then K = 1..3
    assert len((out / "runs.jsonl").read_text().splitlines()) == 8 * 2  # 8 points x 2 seeds: convergence is read off the curves
    assert (out / "world_convergence.png").stat().st_size > 10_000 and "(curve)" in text
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert again.returncode == 0 and "0 runs to train" in again.stderr
    # world-main is a subset of the same runs: it trains nothing more, and its tables say what was left out
    main = subprocess.run(cmd[:6] + ["world-main"] + cmd[7:], capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert main.returncode == 0, main.stderr[-3000:]
    stages = [ln for ln in main.stderr.splitlines() if "runs to train" in ln]
    assert len(stages) == 1 and all(ln.endswith(" 0 runs to train") for ln in stages), stages
    text = (out / "world.md").read_text()
    assert [ln.split("|")[1].strip() for ln in text.splitlines() if ln.startswith("| ") and ln[2].isdigit()] == ["0", "4"]
    assert "Not measured: only all-virtual and all-physical" in text


def test_the_gymnasium_env_on_a_world_loads_no_torch():
    """The in-process truth needs numpy alone: an env user on a world scenario pays no torch import."""
    probe = ("import sys, gymnasium as gym, mavtwin; e = gym.make('mavtwin/MixedFleet-v0', scenario='paper-shadowed', physical=2, "
             "backend='ideal'); e.reset(seed=0); e.step(0); print('torch' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert out.returncode == 0 and out.stdout.strip() == "False", out.stderr[-2000:]
