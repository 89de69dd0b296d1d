"""``mavtwin``: the twin's command line. The grammar is ``parser.py``, one function per
subcommand is ``commands.py``; user errors are one type (``UserError``), caught once here."""

from __future__ import annotations

import sys

from mavtwin.cli.commands import HANDLERS
from mavtwin.cli.parser import build_parser
from mavtwin.errors import FieldError, UserError


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return HANDLERS[args.command](args)
    except KeyboardInterrupt:
        print("mavtwin: interrupted", file=sys.stderr)
        return 130
    except FieldError as exc:  # a flag out of its range: named as the flag
        print(f"mavtwin: error: {exc.as_flag()}", file=sys.stderr)
        return 1
    except UserError as exc:
        print(f"mavtwin: error: {exc}", file=sys.stderr)
        return 1


__all__ = ["main", "build_parser"]
