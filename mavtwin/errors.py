"""mavtwin's user errors: one type, caught once by the command line (see ``sim_vehicles.wire.errors``).

``UserError`` is the wire layer's, so an error the wire raises (a bad URL, a damaged log, a
key file) and one the twin raises are the same kind. ``ConfigError`` is a bad value in a
config dataclass, a scenario or a flag; it is also a ``ValueError``.
"""

from sim_vehicles.wire.errors import BadValue, UserError

ConfigError = BadValue


class FieldError(ConfigError):
    """A config field outside its range: which field of which dataclass, its value and the rule,
    so the command line can name the flag (``--steps -5: must be a whole number > 0``)."""

    def __init__(self, owner: str, field: str, value, rule: str) -> None:
        self.owner, self.field, self.value, self.rule = owner, field, value, rule
        super().__init__(f"{owner}.{field}={value!r}: must be {rule}")

    def as_flag(self) -> str:
        return f"--{self.field.replace('_', '-')} {self.value}: must be {self.rule}"


__all__ = ["UserError", "ConfigError", "FieldError"]
