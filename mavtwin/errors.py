"""mavtwin's user errors: one type, caught once by the command line (see ``sim_vehicles.wire.errors``).

``UserError`` is the wire layer's, so an error the wire raises (a bad URL, a damaged log, a
key file) and one the twin raises are the same kind. ``ConfigError`` is a bad value in a
config dataclass, a scenario or a flag; it is also a ``ValueError``.
"""

from sim_vehicles.wire.errors import BadValue, UserError

ConfigError = BadValue

__all__ = ["UserError", "ConfigError"]
