"""Command-line flags made from the typed config dataclasses, so names, defaults and help
cannot drift: a field ``n_envs`` is the flag ``--n-envs``, its docstring is the help, and the
dataclass holds the one default. Flags default to "not given" (None), so a preset or the
dataclass decides what an absent flag means.
"""

from __future__ import annotations

import argparse
import ast
import inspect
import textwrap
from dataclasses import MISSING, fields

from sim_vehicles.wire.cli_args import list_of

_TYPES = {"int": int, "float": float, "str": str, "str | None": str, "float | None": float, "int | None": int}


def field_docs(cls) -> dict[str, str]:
    """Each field's docstring (the string literal right after it in the class body)."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    body = tree.body[0].body
    docs = {}
    for a, b in zip(body, body[1:]):
        if isinstance(a, ast.AnnAssign) and isinstance(b, ast.Expr) and isinstance(getattr(b, "value", None), ast.Constant):
            docs[a.target.id] = " ".join(str(b.value.value).split())
    return docs


def flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def add_fields(parser: argparse.ArgumentParser, cls, only: tuple[str, ...] | None = None, skip: tuple[str, ...] = (),
               defaults: dict | None = None, unset: str = "none") -> None:
    """A flag per field of ``cls``. ``defaults`` shows (in the help) values that a command
    uses in place of the dataclass's own; ``unset`` says what a field without a default means."""
    docs = field_docs(cls)
    defaults = defaults or {}
    for f in fields(cls):
        if (only is not None and f.name not in only) or f.name in skip:
            continue
        ann = f.type if isinstance(f.type, str) else getattr(f.type, "__name__", str(f.type))
        default = defaults.get(f.name, f.default if f.default is not MISSING else None)
        shown = ",".join(default) if isinstance(default, tuple) else default
        help_ = f"{docs.get(f.name, f.name)} (default: {shown if shown not in ('', None) else unset})".replace("%", "%%")  # argparse formats help with %
        if ann == "bool":
            parser.add_argument(flag(f.name), action=argparse.BooleanOptionalAction, default=None, help=help_)
        elif ann.startswith("tuple[str"):
            parser.add_argument(flag(f.name), type=list_of(str), action="extend", default=None, metavar="A[,B...]", help=help_)
        else:
            parser.add_argument(flag(f.name), type=_TYPES[ann], default=None, metavar=f.name.upper(), help=help_)


def given(args: argparse.Namespace, cls) -> dict:
    """The fields of ``cls`` whose flags were given, converted for the dataclass."""
    out = {}
    for f in fields(cls):
        v = getattr(args, f.name, None)
        if v is not None:
            out[f.name] = tuple(v) if isinstance(v, list) else v
    return out
