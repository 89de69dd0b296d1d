"""A K that changes during training: physical UAVs fly first and teach the twin, then become
virtual on the calibrated model (``agent/k_schedule.py``, the trainer's schedule)."""

import json
import subprocess
import sys

import numpy as np
import pytest

from mavtwin.agent.config import DQNConfig, RunConfig
from mavtwin.agent.dqn import train
from mavtwin.agent.k_schedule import KSchedule
from mavtwin.errors import ConfigError

SLOTS = 50  # both scenarios' episode


def test_a_schedule_reads_back_as_written_and_resolves_shares_against_the_run():
    s = KSchedule.parse("4@0,1@100000,0@300000")
    assert s.text() == "4@0,1@100000,0@300000" and s.first == 4 and not s.constant
    assert [s.k_at(t, 400_000) for t in (0, 99_999, 100_000, 299_999, 300_000, 399_999)] == [4, 4, 1, 1, 0, 0]
    share = KSchedule.parse(" 4@0 , 0@10% ")
    assert share.text() == "4@0,0@10%" and share.starts(300_000) == [(4, 0), (0, 30_000)]
    assert KSchedule.parse("3").constant and KSchedule.parse(3).text() == "3"


@pytest.mark.parametrize("text, why", [
    ("4@0,5@10", "K may only fall"), ("4@5,0@10", "first point must be at transition 0"), ("4@0,0@0%", "outside (0, 100 %]"),
    ("4@0,0@150%", "outside (0, 100 %]"), ("4@0,0@-3", "transition count must be >= 0"), ("4@0,x", "is not K@STEP"),
    ("4@0,0@1e3", "not a transition count"), ("-1", "K must be a whole number"), ("", "is not K@STEP")])
def test_a_bad_schedule_gets_one_line_saying_what_is_wrong(text, why):
    with pytest.raises(ConfigError, match=why.replace("(", r"\(").replace(")", r"\)")) as e:
        KSchedule.parse(text)
    assert "\n" not in str(e.value)


def test_two_points_on_one_transition_and_a_k_past_the_fleet_are_refused():
    with pytest.raises(ConfigError, match="ascending transitions"):
        DQNConfig(physical_schedule="4@0,2@50%,0@100000", steps=200_000)
    with pytest.raises(ConfigError, match="starts at K = 4"):
        DQNConfig(physical=2, physical_schedule="4@0,0@10%")
    with pytest.raises(ConfigError, match="scenario has 4 UAVs"):
        train(DQNConfig(physical_schedule="5@0,0@10%", steps=100))


def _cfg(**kw):
    return DQNConfig(**{"scenario": "paper-shadowed", "n_envs": 8, "steps": 8 * SLOTS * 4, "learning_starts": 64, "batch_size": 32,
                        "select_every": 0, "curve_every": 0, "mavlink_worlds": 0, "checkpoint_every": 8 * SLOTS, **kw})


def test_in_process_the_physical_uavs_become_virtual_and_the_twin_keeps_its_calibration(tmp_path):
    """2 physical UAVs for the first half (two episodes of 8 worlds), then none: the slots
    priced are the ones flown, and the twin's channel stays as it was last fitted."""
    res = train(_cfg(physical_schedule="2@0,0@50%"), run_dir=tmp_path / "r")
    out = json.loads((tmp_path / "r" / "result.json").read_text())
    half = 8 * SLOTS * 2
    assert out["physical_schedule"] == "2@0,0@50%"
    assert out["training_physical_by_k"] == {"2": 2 * half, "0": 0} and out["training_physical_uav_slots"] == 2 * half
    rows = res.history
    assert [np.isfinite(r["twin_residual_var"]) for r in rows] == [True, True, False, False]  # nothing measured after
    fitted = [(r["twin_theta"], r["twin_g0_db"]) for r in rows]
    assert fitted[0] != fitted[1] and fitted[2] == fitted[3]  # refit while flown, kept after
    cal = out["twin_calibration"]
    assert (cal["theta"], cal["g0_db"]) == fitted[3]
    constant = json.loads(_run_json(tmp_path / "c", physical=2))
    assert constant["training_physical_uav_slots"] == 2 * 2 * half and constant["physical_schedule"] == "2"


def _run_json(path, **kw) -> str:
    train(_cfg(**kw), run_dir=path)
    return (path / "result.json").read_text()


def test_a_resume_with_another_schedule_is_refused(tmp_path):
    train(_cfg(physical_schedule="2@0,0@50%"), run_dir=tmp_path / "r")
    with pytest.raises(ConfigError, match="physical_schedule"):
        train(_cfg(physical_schedule="2@0,0@25%", steps=8 * SLOTS * 6), run_dir=tmp_path / "r", resume=True)


def test_a_resume_past_the_switch_goes_on_with_the_later_k(tmp_path):
    run = tmp_path / "r"
    train(_cfg(physical_schedule="2@0,0@1600"), run_dir=run)  # stops at 1600: the switch is due there
    train(_cfg(physical_schedule="2@0,0@1600", steps=8 * SLOTS * 6), run_dir=run, resume=True)
    out = json.loads((run / "result.json").read_text())
    assert out["training_physical_by_k"] == {"2": 2 * 1600, "0": 0}


def test_over_mavlink_the_vehicles_land_when_k_falls_and_only_what_flew_is_priced(tmp_path):
    """One MAVLink world of 1 launched vehicle for the first of two episodes, then none."""
    cfg = DQNConfig(scenario="paper", n_envs=2, steps=2 * SLOTS * 2, learning_starts=32, batch_size=32, select_every=0,
                    curve_every=0, mavlink_worlds=1, physical_schedule="1@0,0@50%")
    train(cfg, RunConfig(), run_dir=tmp_path / "r")
    out = json.loads((tmp_path / "r" / "result.json").read_text())
    assert out["training_measured_uav_slots"] == SLOTS and out["training_physical_uav_slots"] == 2 * SLOTS
    assert out["training_traffic_bytes"] > 0 and out["training_cost_phases"]["landing"]["traffic_bytes"] > 0
    assert out["priced_traffic_bytes"] == pytest.approx(2 * out["training_traffic_bytes"])


def test_the_cli_takes_a_schedule_and_refuses_a_bad_one_in_one_line(tmp_path):
    bad = subprocess.run([sys.executable, "-m", "mavtwin", "train", "--physical", "4@0,5@10", "--out", str(tmp_path / "x")],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "K may only fall" in bad.stderr and len(bad.stderr.strip().splitlines()) == 1


def test_the_schedules_experiment_trains_each_point_and_says_what_it_measured(tmp_path):
    """A smoke test of the experiment's machinery (2 seeds, 1600 transitions: no verdict is
    meant): every schedule is trained, priced by what it flew, and the page says so."""
    from mavtwin.experiments.design import Plan
    from mavtwin.experiments.schedules import points, schedule_experiment, uav_slots
    from mavtwin.model.costs import MeasuredCosts

    plan = Plan(steps=8 * SLOTS * 4, seeds=(0, 1), n_envs=8, per_pair_deltas=(0.8,), reward_deltas=(0.8,), resolve=False)
    mc = MeasuredCosts(0.25, 0.5, plan.steps, 1000)
    page = schedule_experiment(tmp_path, "paper-shadowed", plan, mc, workers=1, log=lambda s: None, fractions=(0.5,))
    text = page.read_text()
    assert "Made by commit" in text and "4@0,0@50%" in text and "4@0,0@50%, calibration off" in text
    assert "The 10 % schedule was not trained" in text  # the hypothesis is not claimed from runs that do not test it
    smoke = schedule_experiment(tmp_path / "t", "paper-shadowed", plan, mc, workers=1, log=lambda s: None, fractions=(0.1,))
    assert "A smoke test: no verdict" in smoke.read_text() and "nan" not in smoke.read_text()
    # G over both spaces: the second page's folder holds the constant points and one schedule pair, every seed
    assert "Without schedules G's best measured point is K = " in smoke.read_text() and "of 2 constant points" in smoke.read_text()
    runs = [json.loads(line) for line in (tmp_path / "runs.jsonl").read_text().splitlines()]
    assert len(runs) == len(points(4, 0.8, (0.5,))) * 2
    half = [r for r in runs if r["schedule"] == "4@0,0@50%"]
    assert half and all(uav_slots(r) == 4 * plan.steps / 2 for r in half)
    assert all(uav_slots(r) == 4 * plan.steps for r in runs if r["physical"] == 4 and not r["schedule"])
    assert (tmp_path / "schedules_convergence.png").stat().st_size > 0


@pytest.mark.parametrize("kept, holds", [(0.8, True), (0.2, False)])
def test_the_hypothesis_sentence_turns_with_what_the_runs_show(kept, holds):
    from mavtwin.experiments import schedules
    from mavtwin.experiments.design import Plan
    from mavtwin.model.costs import Weights
    from mavtwin.model.scenario import load

    plan = Plan(steps=100_000, seeds=tuple(range(6)), n_envs=8, per_pair_deltas=(0.8,), reward_deltas=(0.8,))
    pts = schedules.points(4, 0.8, (0.10,))
    base = {"all-virtual": 1700.0, "all-physical": 1760.0}
    by = {}
    for p in pts:
        r0 = base.get(schedules.label(p, 4), 1700.0 + 60.0 * kept)
        slots = 4 * plan.steps * (0.1 if len(p) >= 5 else p[0] / 4)
        by[p] = [{"sum_rate": r0 + 0.5 * (s % 3), "physical": p[0], "steps": plan.steps, "physical_uav_slots": slots}
                 for s in plan.seeds]
    _, rows = schedules._table(by, pts, 4, plan, Weights.of(load("paper-shadowed").costs).array(), 1e-4)
    text = schedules._hypothesis(rows, pts, 4, plan)
    assert f"kept {round(100 * kept)} % of all-physical's gain" in text and "at 10.0 % of its physical UAV-slots" in text
    assert ("the hypothesis (most of the gain at about a tenth of the price) holds" in text) == holds
    shortest = schedules._shortest(rows, pts, plan)
    assert ("The shortest schedule that keeps most of it is `4@0,0@10%`" in shortest) == holds
    assert ("No schedule of the sweep keeps most of the gain" in shortest) == (not holds)


@pytest.mark.parametrize("shift", [0.0, 25.0])
def test_in_a_world_without_one_the_page_says_from_the_runs_whether_schedules_moved_r(shift):
    from mavtwin.experiments import schedules
    from mavtwin.experiments.design import Plan
    from mavtwin.model.costs import Weights
    from mavtwin.model.scenario import load

    plan = Plan(steps=100_000, seeds=tuple(range(8)), n_envs=8, per_pair_deltas=(0.8,), reward_deltas=(0.8,))
    pts = schedules.points(4, 0.8, (0.10,))
    # per point j, seed s: +-1 alternating, so every difference has mean 0 but a spread (j odd: the other phase)
    by = {p: [{"sum_rate": 1980.0 + (shift if len(p) >= 5 and p[3] else 0.0) + 2.0 * ((s + j) % 2) - 1.0,
               "physical": p[0], "steps": plan.steps} for s in plan.seeds] for j, p in enumerate(pts)}
    _, rows = schedules._table(by, pts, 4, plan, Weights.of(load("paper").costs).array(), 1e-4)
    text = schedules._no_world(rows, pts, 4, plan)
    assert "nothing to calibrate" in text
    assert ("no schedule's R differs from all-virtual's or all-physical's" in text) == (shift == 0.0)
    assert ("`4@0,0@10%` vs all-virtual +25.0" in text) == (shift > 0.0)


def test_vehicle_urls_that_do_not_fit_the_schedules_first_k_get_one_line(tmp_path):
    urls = ",".join(f"udpout:127.0.0.1:{p}" for p in (14601, 14602, 14603))
    bad = subprocess.run([sys.executable, "-m", "mavtwin", "train", "--physical", "2@0,0@50%", "--vehicles", urls,
                          "--out", str(tmp_path / "x")], capture_output=True, text=True, timeout=120)
    assert bad.returncode != 0 and "not a multiple of --physical 2" in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1 and not (tmp_path / "x").exists()


def test_where_there_is_no_world_calibration_off_would_repeat_the_run_to_the_bit_so_it_is_not_trained(tmp_path):
    from mavtwin.experiments.design import Plan
    from mavtwin.experiments.schedules import schedule_experiment
    from mavtwin.experiments.sweep import RunSpec, run_one
    from mavtwin.model.costs import MeasuredCosts

    on, off = (run_one(RunSpec(4, 0.8, 0, 8 * SLOTS * 2, n_envs=8, calibrate=c, schedule="4@0,0@50%")) for c in (True, False))
    assert (on["physical_return"], on["curve"]) == (off["physical_return"], off["curve"])
    plan = Plan(steps=8 * SLOTS * 2, seeds=(0, 1), n_envs=8, per_pair_deltas=(0.8,), reward_deltas=(0.8,), resolve=False)
    page = schedule_experiment(tmp_path, "paper", plan, MeasuredCosts(0.25, 0.5, plan.steps, 1000), workers=1, log=lambda s: None,
                               fractions=(0.5,)).read_text()
    assert "calibration off" not in page.split("## Is the gain")[0] and "Nothing to calibrate here" in page
    runs = [json.loads(line) for line in (tmp_path / "runs.jsonl").read_text().splitlines()]
    assert len(runs) == 3 * 2 and all(r["calibrate"] for r in runs)
