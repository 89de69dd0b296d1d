"""The radio world behind the wire: users, the true channel, and how it departs from the
twin's model. The simulator hosts it; the twin only hears what the UAVs report of it."""

from .spec import WorldError, WorldSpec, read_world
from .truth import World, load_world

__all__ = ["World", "WorldError", "WorldSpec", "load_world", "read_world"]
