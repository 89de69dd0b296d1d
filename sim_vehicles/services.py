"""Per-message handlers of a vehicle: commands, modes, parameters, set-points, streams,
missions, MAVFTP and TIMESYNC. Each takes (vehicle, msg) and queues its replies."""

from __future__ import annotations

import math
from typing import Callable

from . import commands, setpoints
from .autopilot import ACCEPTED, DENIED
from .streams import GROUPS, streamable
from .vehicle_api import VehicleHandle
from .wire import param_encoding
from .wire.dialect import mavlink as m

FTP_NAK = 129
FTP_ERR_UNKNOWN_COMMAND = 7
MAX_STREAM_HZ = 500


def command_long(v: VehicleHandle, msg) -> None:
    p = [msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7]
    result, text = commands.handle(v, msg.command, p)
    v.ack(msg, msg.command, result, text)


def command_int(v: VehicleHandle, msg) -> None:
    # x/y are scaled integers; param-style commands here use only params 1-4 and z.
    p = [msg.param1, msg.param2, msg.param3, msg.param4, float(msg.x), float(msg.y), msg.z]
    result, text = commands.handle(v, msg.command, p)
    v.ack(msg, msg.command, result, text)


def set_mode(v: VehicleHandle, msg) -> None:
    # ArduPilot acknowledges SET_MODE with a COMMAND_ACK whose command is the message id.
    if not msg.base_mode & m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
        v.ack(msg, m.MAVLINK_MSG_ID_SET_MODE, DENIED, "Mode: only custom modes are supported")
        return
    result, text = v.autopilot.set_mode(msg.custom_mode, v.state, v.now_us)
    v.ack(msg, m.MAVLINK_MSG_ID_SET_MODE, result, text)


def _param_value(v: VehicleHandle, i: int) -> m.MAVLink_param_value_message:
    spec = v.params.specs[i]
    value = param_encoding.encode(v.params.values[spec.name], spec.kind, bytewise=v.autopilot.px4)  # PX4: an integer's bytes
    return m.MAVLink_param_value_message(spec.name.encode(), value, spec.kind, len(v.params), i)


def send_param(v: VehicleHandle, name: str) -> None:
    """A PARAM_VALUE nobody asked for: what ArduPilot sends when it saves a value itself."""
    v.send(_param_value(v, v.params.index[name]), to_all=True)


def param_request_list(v: VehicleHandle, msg) -> None:
    for i in range(len(v.params)):
        v.send(_param_value(v, i))


def param_request_read(v: VehicleHandle, msg) -> None:
    if msg.param_index >= 0:
        i = msg.param_index if msg.param_index < len(v.params) else None
    else:
        name = msg.param_id.decode(errors="replace") if isinstance(msg.param_id, bytes) else msg.param_id
        i = v.params.index.get(name)
    if i is not None:
        v.send(_param_value(v, i))


def param_set(v: VehicleHandle, msg) -> None:
    name = msg.param_id.decode(errors="replace") if isinstance(msg.param_id, bytes) else msg.param_id
    i = v.params.index.get(name)
    if i is None:
        return  # as ArduPilot: an unknown name gets no answer
    kind = v.params.specs[i].kind
    if v.autopilot.px4 and msg.param_type != kind:  # PX4 SITL ignores it: no echo, the value kept, nothing said
        v.ignored["param_set:type_mismatch"] += 1
        return
    why = v.params.set(name, param_encoding.decode(msg.param_value, kind, bytewise=v.autopilot.px4))
    if why:
        v.statustext(f"Param refused: {why}", m.MAV_SEVERITY_WARNING)  # (chunked past 50 bytes by the vehicle)
    v.send(_param_value(v, i), to_all=True)  # the value now in force, on every link (as ArduPilot's PARAM_SET)


def _setpoint(v: VehicleHandle, msg, parse) -> None:
    sp, why = parse(v, msg)
    if sp is None:
        v.ack(msg, msg.get_msgId(), DENIED, f"Set-point refused: {why}")
        return
    result = v.autopilot.set_target(sp)
    if result != ACCEPTED:
        v.ack(msg, msg.get_msgId(), result)


def set_position_target_local_ned(v: VehicleHandle, msg) -> None:
    _setpoint(v, msg, setpoints.from_local)


def set_position_target_global_int(v: VehicleHandle, msg) -> None:
    _setpoint(v, msg, setpoints.from_global)


def request_data_stream(v: VehicleHandle, msg) -> None:
    ids = GROUPS.get(msg.req_stream_id, ())
    rate = min(msg.req_message_rate, MAX_STREAM_HZ)
    for msg_id in (i for i in ids if streamable(i, v.autopilot.flavour.name)):
        v.streams.set(msg_id, int(1e6 / rate) if msg.start_stop and rate > 0 else None, v.now_us)


def mission_request_list(v: VehicleHandle, msg) -> None:
    v.send(
        m.MAVLink_mission_count_message(msg.get_srcSystem(), msg.get_srcComponent(), 0, getattr(msg, "mission_type", 0))
    )


def file_transfer_protocol(v: VehicleHandle, msg) -> None:
    req = bytes(msg.payload)
    seq = (req[0] | req[1] << 8) if len(req) >= 2 else 0
    session = req[2] if len(req) > 2 else 0
    req_op = req[3] if len(req) > 3 else 0
    nak = [0] * 251
    nak[0], nak[1] = (seq + 1) & 0xFF, ((seq + 1) >> 8) & 0xFF
    nak[2], nak[3], nak[4], nak[5] = session, FTP_NAK, 1, req_op
    nak[12] = FTP_ERR_UNKNOWN_COMMAND
    v.send(m.MAVLink_file_transfer_protocol_message(0, msg.get_srcSystem(), msg.get_srcComponent(), nak))


def timesync(v: VehicleHandle, msg) -> None:
    if msg.tc1 == 0:
        v.send(m.MAVLink_timesync_message(v.now_us * 1000, msg.ts1))


def rc_channels_override(v: VehicleHandle, msg) -> None:
    """The pilot's transmitter: only the flight-mode channel is read (``rc_switch.py``)."""
    ch = int(v.params["FLTMODE_CH"]) if not v.autopilot.px4 else 0
    if not ch:
        v.ignored["rc_override:no_mode_channel"] += 1  # (the px4 flavour reads no mode switch from it)
        return
    pwm = getattr(msg, f"chan{ch}_raw", None)  # chan9-18 are MAVLink 2 extensions: absent in a v1 frame
    if pwm is None:
        return
    hold = v.params["RC_OVERRIDE_TIME"]
    v.mode_switch.override(int(pwm), v.now_us, math.inf if hold < 0 else hold)  # < 0: held until released, as ArduCopter


def heartbeat(v: VehicleHandle, msg) -> None:
    pass  # peers are an I/O matter; the adapter tracks who talks to the vehicle


DISPATCH: dict[int, Callable[[VehicleHandle, object], None]] = {
    m.MAVLINK_MSG_ID_HEARTBEAT: heartbeat,
    m.MAVLINK_MSG_ID_COMMAND_LONG: command_long,
    m.MAVLINK_MSG_ID_COMMAND_INT: command_int,
    m.MAVLINK_MSG_ID_SET_MODE: set_mode,
    m.MAVLINK_MSG_ID_PARAM_REQUEST_LIST: param_request_list,
    m.MAVLINK_MSG_ID_PARAM_REQUEST_READ: param_request_read,
    m.MAVLINK_MSG_ID_PARAM_SET: param_set,
    m.MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED: set_position_target_local_ned,
    m.MAVLINK_MSG_ID_SET_POSITION_TARGET_GLOBAL_INT: set_position_target_global_int,
    m.MAVLINK_MSG_ID_REQUEST_DATA_STREAM: request_data_stream,
    m.MAVLINK_MSG_ID_MISSION_REQUEST_LIST: mission_request_list,
    m.MAVLINK_MSG_ID_FILE_TRANSFER_PROTOCOL: file_transfer_protocol,
    m.MAVLINK_MSG_ID_TIMESYNC: timesync,
    m.MAVLINK_MSG_ID_RC_CHANNELS_OVERRIDE: rc_channels_override,
}
