"""pymavlink's default client speaks MAVLink 1 until it hears MAVLink 2. ArduPilot takes its
frames and answers in MAVLink 2 (the client then switches); so does the simulator. Run in a
process of its own, without MAVLINK20, exactly as a plain script would."""

import json
import os
import subprocess
import sys

CLIENT = r"""
import json, sys, time
from pymavlink import mavutil
c = mavutil.mavlink_connection(sys.argv[1], source_system=255, source_component=190)
sent_v1 = not c.mavlink20()
deadline, hb = time.monotonic() + 15, None
while time.monotonic() < deadline and hb is None:
    c.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    hb = c.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
out = {"sent_v1": sent_v1, "heartbeat": hb is not None}
if hb is not None:
    out["reply_marker"] = hb.get_msgbuf()[0]
    c.mav.param_request_read_send(1, 1, b"SYSID_THISMAV", -1)
    end, pv = time.monotonic() + 5, None
    while time.monotonic() < end and pv is None:  # ArduPilot also sends values it saves itself, unasked
        got = c.recv_match(type="PARAM_VALUE", blocking=True, timeout=1)
        pv = got if got is not None and got.param_id == "SYSID_THISMAV" else None
    out["param"] = None if pv is None else pv.param_value
print(json.dumps(out))
"""


def test_a_default_pymavlink_v1_client_gets_v2_answers(fleet_factory):
    fleet = fleet_factory(1)
    env = {k: v for k, v in os.environ.items() if k != "MAVLINK20"}
    r = subprocess.run([sys.executable, "-c", CLIENT, f"udpout:127.0.0.1:{fleet.base_port}"], capture_output=True, text=True,
                       timeout=60, env=env)
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["sent_v1"] and out["heartbeat"], (out, r.stderr[-2000:])
    assert out["reply_marker"] == 0xFD  # answered in MAVLink 2, as ArduPilot does
    assert out["param"] == 1.0
    v = fleet.stop()["vehicles"][0]
    assert "mavlink1" not in v["rejected"] and v["frames_in_v1"] >= 1, v
