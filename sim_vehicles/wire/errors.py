"""The one error type for user errors, on both sides of the wire.

A ``UserError`` is anything a person can fix or must be told: a bad URL, flag or config
value, a damaged log, a key file, a vehicle that stopped answering. Each command line
catches it once and prints its message; any other exception is a bug and keeps its
traceback.
"""


class UserError(Exception):
    """Its message says what is wrong and, where it can, how to fix it."""


class BadValue(UserError, ValueError):
    """A value given by a person (flag, config, file) is out of its range or malformed."""
