"""The command-line grammar both programs (``sim-vehicles`` and ``mavtwin``) share.

- A bad value gets one line naming the option, and exit status 2.
- A list flag takes comma-separated items, and repeating it adds more:
  ``--vehicles A,B`` is ``--vehicles A --vehicles B``.
"""

from __future__ import annotations

import argparse
import math
from typing import Callable

from .errors import UserError


class Help(argparse.RawDescriptionHelpFormatter):
    """Every help in one style: each option's default as ``(default: X)`` where its help does
    not already say it, the description's own line breaks kept (its examples), and no
    reStructuredText double backticks (a docstring's) in what a terminal shows."""

    def _get_help_string(self, action):
        text = (action.help or "").replace("``", "")
        empty = action.default is None or action.default is False or action.default == [] or action.default == argparse.SUPPRESS
        quiet = empty or not action.option_strings or "default" in text or "%(default)" in text
        return text if quiet else f"{text} (default: %(default)s)"

    def _format_text(self, text):
        return super()._format_text(text.replace("``", ""))


class OneLineParser(argparse.ArgumentParser):
    """Bad values get one line naming the option, not a usage dump. Helps in one style (``Help``)."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("formatter_class", Help)
        super().__init__(*args, **kwargs)

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def checked(parse: Callable[[str], object]) -> Callable[[str], object]:
    """An argparse type from a parser that raises ``UserError``/``ValueError`` with a message."""

    def conv(text: str):
        try:
            return parse(text)
        except (UserError, ValueError) as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    conv.__name__ = getattr(parse, "__name__", "value")
    return conv


def list_of(item: Callable[[str], object]) -> Callable[[str], list]:
    """The type of a list flag (use with ``action="extend"``): comma-separated items."""
    one = checked(item)

    def conv(text: str) -> list:
        parts = [p.strip() for p in text.split(",")]
        if not all(parts):
            raise argparse.ArgumentTypeError(f"empty item in the list {text!r}")
        return [one(p) for p in parts]

    return conv


def positive(kind: type) -> Callable[[str], object]:
    def check(text: str):
        try:
            v = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a {kind.__name__}") from None
        if not (v > 0 and math.isfinite(v)):
            raise argparse.ArgumentTypeError(f"must be positive, got {text!r}")
        return v

    check.__name__ = kind.__name__
    return check


__all__ = ["OneLineParser", "checked", "list_of", "positive"]
