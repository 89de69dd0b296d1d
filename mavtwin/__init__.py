"""mavtwin: a digital twin that mirrors physical UAVs over MAVLink, adds virtual ones, and
trains a DQN over the mixed fleet."""

__version__ = "0.1.0"
