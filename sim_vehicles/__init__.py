"""sim_vehicles: a fleet of simulated MAVLink 2 multirotors on UDP, for any ground station.

It imports nothing from mavtwin: the twin and the vehicles meet only on the wire.
"""

from .server import Fleet, FleetConfig
from .vehicle import Vehicle

__version__ = "0.1.0"
__all__ = ["Fleet", "FleetConfig", "Vehicle", "__version__"]
