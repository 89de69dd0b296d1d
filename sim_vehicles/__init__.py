"""sim_vehicles: a fleet of simulated MAVLink 2 multirotors on UDP, for any ground station.

It imports nothing from mavtwin: the twin and the vehicles meet only on the wire, whose
shared vocabulary (``sim_vehicles.wire``) imports neither side. This ``__init__`` loads
nothing, so a ground station that imports the wire does not load the simulator.
"""

__version__ = "0.1.0"
