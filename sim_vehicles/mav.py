"""The MAVLink 2 dialect both sides of the wire use, without pymavlink.mavutil's global state.

The ardupilotmega dialect is a superset of common, so ArduPilot ground-station extras parse
as what they are instead of as foreign frames; the vehicles themselves send only common
messages.
"""

from pymavlink.dialects.v20 import ardupilotmega as mavlink

MAV = mavlink
#: Command the fleet's simulator component takes to advance lockstep time (param1 = dt in ms).
CMD_LOCKSTEP_ADVANCE = mavlink.MAV_CMD_USER_1
#: System and component id of the fleet's simulator component (lockstep clock).
SIM_SYSID = 250
SIM_COMPID = mavlink.MAV_COMP_ID_USER1

__all__ = ["MAV", "mavlink", "CMD_LOCKSTEP_ADVANCE", "SIM_SYSID", "SIM_COMPID"]
