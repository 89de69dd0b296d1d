"""The position laws, pure: ArduCopter's approach overshoots home as ArduCopter 4.5.2 SITL
does and creeps back, so the twin's homing rule ends at the turn."""

import pytest

from sim_vehicles import kinematics as kin
from sim_vehicles import response
from sim_vehicles.params import ParamTable
from sim_vehicles.position_laws import law_xy_for

# ArduCopter 4.5.2 SITL homing from 19.7 m after a 2 m/s leg: position north of home, m, at 4 Hz
SITL = {4.5: 3.448, 5.0: 1.840, 5.5: 0.652, 6.0: -0.081, 6.5: -0.422}
SITL_OVERSHOOT_M, SITL_END_S = 0.488, 6.75


def _home(px4: bool = False, seconds: float = 14.0) -> dict[float, tuple[float, float]]:
    p = ParamTable(flavour="px4" if px4 else "ardupilot")
    r, law, vmax = response.for_flavour(p, px4), law_xy_for(px4), p["WPNAV_SPEED"] / 100.0
    pos, v, cv, ca, i = (19.74, 0.0, -5.0), (0.27, 0.0, 0.0), (0.27, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0)
    out, t = {}, 0.0
    while t < seconds - 1e-9:  # the position law at the simulator's 10 Hz
        tx, ty = law(-pos[0], -pos[1], kin.State(x=pos[0], y=pos[1], vx=v[0], vy=v[1]), r, vmax)
        pos, v, cv, ca, _, i = response.advance(pos, v, cv, ca, (tx, ty, 0.0), r, 0.1, i)
        t = round(t + 0.1, 6)
        out[round(t, 2)] = (pos[0], v[0])
    return out


def test_arducopters_approach_overshoots_home_as_sitl_does_and_creeps_back():
    flight = _home(px4=False)
    assert all(abs(flight[t][0] - x) < 0.12 for t, x in SITL.items())
    xs = [x for x, _ in flight.values()]
    assert min(xs) == pytest.approx(-SITL_OVERSHOOT_M, abs=0.03)
    turn = min(flight, key=lambda t: flight[t][0])
    assert all(abs(v) < 0.3 for t, (_, v) in flight.items() if t >= turn)  # the creep back is slower than the homing rule's 0.3
    assert abs(flight[14.0][0]) < 0.2  # and it does come back


@pytest.mark.parametrize("phase", [0.0, 0.05, 0.1, 0.15, 0.2])
def test_homing_ends_at_the_turn_on_any_sample_phase(phase):
    # the end lies on the twin's quarter-second grid, the law steps at 10 Hz: within 0.35 s of
    # SITL's 6.75 (measured: 7.0, 6.8, 7.1, 6.9, 6.7 s at these phases)
    flight = _home(px4=False)
    ends = [t for k in range(1, 60) if (t := round(phase + 0.25 * k, 2)) in flight
            and abs(flight[t][0]) < 1.0 and abs(flight[t][1]) < 0.3]
    assert abs(ends[0] - SITL_END_S) <= 0.35 + 1e-9, ends[0]

