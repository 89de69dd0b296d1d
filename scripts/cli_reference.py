"""Write docs/cli.md, the command-line reference, from the parsers themselves.

Every program's and every subcommand's ``--help``, as argparse prints it at 100 columns, so
the reference cannot drift from the code: ``tests/test_docs.py`` regenerates it and fails
on any difference.

    .venv/bin/python scripts/cli_reference.py          # rewrite docs/cli.md
    .venv/bin/python scripts/cli_reference.py --check  # exit 1 if docs/cli.md is stale
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

OUT = Path(__file__).resolve().parents[1] / "docs" / "cli.md"
COLUMNS = "100"


def _parsers() -> list[tuple[str, argparse.ArgumentParser]]:
    from mavtwin.cli import build_parser as mavtwin_parser
    from sim_vehicles.cli import build_parser as sim_parser
    from sim_vehicles.fit.cli import build_parser as fit_parser
    from sim_vehicles.world.cli import build_parser as world_parser

    return [("mavtwin", mavtwin_parser()), ("sim-vehicles", sim_parser()), ("sim-vehicles fit", fit_parser()),
            ("radio-world", world_parser())]


def _subcommands(p: argparse.ArgumentParser) -> list[tuple[str, argparse.ArgumentParser]]:
    for action in p._actions:
        if isinstance(action, argparse._SubParsersAction):
            return list(action.choices.items())
    return []


def render() -> str:
    os.environ["COLUMNS"] = COLUMNS  # argparse wraps to the terminal's width: fix it
    lines = ["# Command-line reference", "",
             "Generated from the parsers by `scripts/cli_reference.py`; `tests/test_docs.py` fails if it is stale.",
             "The commands live in `.venv/bin/` (or `source .venv/bin/activate` first).", ""]
    for name, p in _parsers():
        lines += [f"## `{name}`", "", "```text", p.format_help().rstrip(), "```", ""]
        for sub, sp in _subcommands(p):
            lines += [f"### `{name} {sub}`", "", "```text", sp.format_help().rstrip(), "```", ""]
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="only check that docs/cli.md is current (exit 1 if not)")
    args = ap.parse_args()
    text = render()
    if args.check:
        if not OUT.is_file() or OUT.read_text() != text:
            print(f"{OUT} is stale: run scripts/cli_reference.py", file=sys.stderr)
            return 1
        return 0
    OUT.write_text(text)
    print(f"wrote {OUT} ({len(text.splitlines())} lines)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
