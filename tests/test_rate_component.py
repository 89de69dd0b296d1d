"""The rate-report payload component, tested once against its spec (``wire/rate_component.py``),
and its two adapters, the simulator's payload and radio-world's relay, answering as one."""

import math

import numpy as np
import pytest
from conftest import quick_vehicle

from mavtwin.model.scenario import packaged_dir
from sim_vehicles.wire import compact_report, rate_report
from sim_vehicles.wire.codec import FrameCodec
from sim_vehicles.wire.dialect import command_long
from sim_vehicles.wire.dialect import mavlink as m
from sim_vehicles.wire.rate_component import RateComponent
from sim_vehicles.world import load_world
from sim_vehicles.world.payload import RatePayload

SET, REQ = m.MAV_CMD_SET_MESSAGE_INTERVAL, m.MAV_CMD_REQUEST_MESSAGE
RATES, POS = rate_report.RATES, m.MAVLINK_MSG_ID_LOCAL_POSITION_NED
A, D, F, U = m.MAV_RESULT_ACCEPTED, m.MAV_RESULT_DENIED, m.MAV_RESULT_FAILED, m.MAV_RESULT_UNSUPPORTED

# (command, param1, param2) -> result, from the spec in the module's docstring
SPEC = [
    ((SET, RATES, 1e6), A), ((SET, RATES, 60e6), A), ((SET, RATES, -1), A), ((SET, RATES, 0), A),
    ((SET, RATES, 61e6), D), ((SET, RATES, -5), D), ((SET, RATES, math.nan), D), ((SET, RATES, math.inf), D),
    ((SET, POS, 1e6), U), ((REQ, POS, 0), U), ((m.MAV_CMD_COMPONENT_ARM_DISARM, 1, 0), U),
]


def _cmd(command, p1, p2, sysid=1):
    msg = command_long(sysid, command, p1, p2, target_component=rate_report.RATE_COMPID)
    return FrameCodec(255, 190).decode(FrameCodec(255, 190).encode(msg))[0]  # as it arrives: decoded off the wire


@pytest.mark.parametrize("args, result", SPEC)
def test_the_component_answers_as_its_spec_says(args, result):
    c = RateComponent()
    reply = c.command(_cmd(*args), lambda: pytest.fail("measured for a command that does not ask"))
    assert reply.result == result
    assert reply.interval_changed == (result == A)


def test_an_interval_sets_and_stops_the_stream_and_a_refusal_keeps_it():
    c = RateComponent()
    c.command(_cmd(SET, RATES, 250_000), list)
    assert c.interval_us == 250_000
    c.command(_cmd(SET, RATES, 61e6), list)
    assert c.interval_us == 250_000
    c.command(_cmd(SET, RATES, -1), list)
    assert c.interval_us is None


def test_a_request_is_a_report_now_or_failed_without_one():
    c = RateComponent()
    assert c.command(_cmd(REQ, RATES, 0), list).result == F
    frames = rate_report.encode(5_000, [1.0] * 60)
    reply = c.command(_cmd(REQ, RATES, 0), lambda: frames)
    assert (reply.result, reply.reports) == (A, frames)


def _sim_answers(args):
    """The simulator's payload, once its position estimate is up: (ACK result, report chunks)."""
    v = quick_vehicle(1, world=load_world("paper-shadowed", packaged_dir()))
    t = 20_000_000
    v.tick(t)
    v.receive(_cmd(*args), t)
    out = v.tick(t)
    acks = [x for x in out if x.get_type() == "COMMAND_ACK" and getattr(x, "sender_compid", None) == rate_report.RATE_COMPID]
    assert len(acks) == 1, out
    return acks[0].result, sum(rate_report.is_report(x) for x in out)


def _relay_answers(args):
    """radio-world's relay, after it has seen the vehicle's heartbeat and one position."""
    p = RatePayload(load_world("paper-shadowed", packaged_dir()))
    vehicle = FrameCodec(1, 1)
    p.from_vehicle(vehicle.encode(m.MAVLink_heartbeat_message(m.MAV_TYPE_QUADROTOR, m.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 0, 3, 3)))
    p.from_vehicle(vehicle.encode(m.MAVLink_local_position_ned_message(20_000, 1.0, 2.0, -10.0, 0, 0, 0)))
    rx = FrameCodec(0, 0)
    out = [x for buf in p.from_twin(FrameCodec(255, 190).encode(_cmd(*args))).to_twin for x in rx.decode(buf)]
    acks = [x for x in out if x.get_type() == "COMMAND_ACK"]
    assert len(acks) == 1 and acks[0].get_srcComponent() == rate_report.RATE_COMPID
    return acks[0].result, sum(rate_report.is_report(x) for x in out)


@pytest.mark.parametrize("args, result", [*SPEC, ((REQ, RATES, 0), A)])
def test_the_simulators_payload_and_the_relay_answer_as_one(args, result):
    n_chunks = -(-load_world("paper-shadowed", packaged_dir()).users.shape[0] // rate_report.PER_CHUNK)
    want = (result, n_chunks if args[0] == REQ and result == A else 0)
    assert _sim_answers(args) == want
    assert _relay_answers(args) == want


def test_a_station_that_asks_for_the_compact_format_gets_one_tunnel_frame_addressed_to_it():
    """Either end answers in the format asked for last: TUNNEL asked, TUNNEL sent, to the asker."""
    tunnel = compact_report.REPORT
    assert _sim_answers((REQ, tunnel, 0)) == (A, 1) and _relay_answers((REQ, tunnel, 0)) == (A, 1)
    c = RateComponent()
    assert c.command(_cmd(SET, tunnel, 1e6), list).result == A and c.msg_id == tunnel and c.target == (255, 190)
    frame = c.encode(3_000_000, [2.0, 4.0, 8.0])[0]
    assert cr_target(frame) == (255, 190) and compact_report.decode(frame)[:3] == (3000, 3, 0)
    assert c.command(_cmd(SET, RATES, 1e6), list).result == A and c.encode(0, [1.0])[0].get_type() == "DEBUG_FLOAT_ARRAY"


def cr_target(frame) -> tuple[int, int]:
    return frame.target_system, frame.target_component


def test_a_report_past_the_user_limit_is_refused_on_both_ends():
    with pytest.raises(ValueError, match="at most"):
        rate_report.encode(0, np.broadcast_to(0.0, (rate_report.MAX_USERS + 1,)))
    msg = rate_report.encode(0, [1.0])[0]
    msg.data = [float(rate_report.MAX_USERS + 1), 0.0, *msg.data[2:]]
    with pytest.raises(rate_report.BadReport, match="over the limit"):
        rate_report.chunk(msg, rate_report.MAX_USERS + 1)
