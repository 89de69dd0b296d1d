"""The twin flies PX4: `mavtwin train --vehicles` over a px4-flavour fleet, lockstep and
free-running, and `mavtwin evaluate` over a fleet that mixes both flavours."""

import json
import subprocess
import sys

from sim_vehicles.wire.signing import write_key

ARGS = ["--n-envs", "64", "--physical", "2", "--delta", "0.8", "--seed", "3"]


def _mavtwin(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "mavtwin", *args], capture_output=True, text=True, timeout=timeout)


def _priced(run) -> dict:
    return json.loads((run / "result.json").read_text())


def test_train_over_px4_lockstep_then_free_running_then_evaluate_a_mixed_fleet(tmp_path, fleet_factory):
    key = write_key(tmp_path / "fleet.key")  # signed, as for ArduPilot: PX4 vehicles obey only signed frames
    px4 = fleet_factory(2, "--lockstep", "--flavour", "px4", "--signing-key", str(key))
    run = tmp_path / "lock"
    r = _mavtwin("train", *ARGS, "--steps", "6400", "--checkpoint-every", "3200", "--out", str(run),
                 "--vehicles", ",".join(px4.urls), "--clock", px4.clock_url, "--signing-key", str(key))
    assert r.returncode == 0, r.stderr[-3000:]
    res = _priced(run)
    assert res["mavlink_worlds"] == 1 and res["training_traffic_bytes"] > 20_000 and res["training_energy_j"] > 1_000
    phases = res["training_cost_phases"]  # costs by phase, as for ArduPilot, summing to the totals
    assert sum(p["traffic_bytes"] for p in phases.values()) == res["training_traffic_bytes"]
    assert phases["slots"]["energy_j"] > 0 and phases["homing"]["traffic_bytes"] > 0 and res["training_energy_unreported"] == []
    # the px4 flavour reports volts and % only, as SIH does: the energy is the power model's, and says so
    assert set(res["training_energy_estimated"].values()) == {"model"} and len(res["training_energy_estimated"]) == 2
    assert "energy estimated (no energy counter or current in BATTERY_STATUS)" in r.stdout
    assert px4.alive()
    px4.stop()

    # free-running at 20x: the set-point stream keeps up in the vehicles' time (0.25 s of it)
    free = fleet_factory(2, "--flavour", "px4", "--speedup", "20")
    run2 = tmp_path / "free"
    r = _mavtwin("train", *ARGS, "--steps", "3200", "--checkpoint-every", "3200", "--out", str(run2),
                 "--vehicles", ",".join(free.urls))
    assert r.returncode == 0, r.stderr[-3000:]
    res2 = _priced(run2)
    assert res2["training_traffic_bytes"] > 10_000 and res2["training_energy_j"] > 1_000
    free.stop()

    # the physical space on a fleet of both autopilots: odd ids ArduPilot, even ids PX4
    mixed = fleet_factory(4, "--lockstep", "--flavour", "ardupilot,px4")
    r = _mavtwin("evaluate", str(run), "--json", "--vehicles", ",".join(mixed.urls), "--clock", mixed.clock_url)
    assert r.returncode == 0, r.stderr[-3000:]
    out = json.loads(r.stdout)
    assert out["slots"] == 50 and 1600 < out["sum_rate"] < 2113
    assert out["evaluation_traffic_bytes"] > 10_000 and out["evaluation_energy_j"] > 1_000
