"""mavtwin: a digital twin that mirrors physical UAVs over MAVLink, adds virtual ones, and
trains a DQN over the mixed fleet.

docs/ARCHITECTURE.md is the map: the layers and which may import which (a test checks it),
the path of one heading command from the agent to the wire and back, and where each concern
lives."""

from mavtwin.envs.registration import register as _register

__version__ = "0.1.0"
_register()
