"""mavtwin: a digital twin that mirrors physical UAVs over MAVLink, adds virtual ones, and
trains a DQN over the mixed fleet."""

from mavtwin.envs.registration import register as _register

__version__ = "0.1.0"
_register()
