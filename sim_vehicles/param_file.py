"""Parameter files, in the format ArduPilot's ``.parm`` files and SITL's ``--defaults`` use.

One ``NAME VALUE`` (or ``NAME,VALUE``) per line; ``#`` starts a comment. ``sim-vehicles fit``
writes them, ``sim-vehicles --param-file`` reads them. A real autopilot's file names hundreds
of parameters this simulator does not model: those are skipped and counted, not refused, so
a user's own ``.parm`` loads as it is. A value that is no number is refused, naming its line.
"""

from __future__ import annotations

import math
from pathlib import Path

from .params import FLAVOUR_SPECS
from .wire.errors import BadValue


def read(path: str | Path, flavour: str) -> tuple[dict[str, float], list[str]]:
    """(the values of this flavour's parameters, the names skipped)."""
    p = Path(path)
    try:
        text = p.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise BadValue(f"--param-file {p}: cannot read it ({exc})") from None
    specs = {s.name: s for s in FLAVOUR_SPECS[flavour]}
    values, skipped = {}, []
    for n, line in enumerate(text.splitlines(), 1):
        body = line.split("#", 1)[0].strip()
        if not body:
            continue
        parts = body.replace(",", " ").split()
        if len(parts) != 2:
            raise BadValue(f"--param-file {p}:{n}: want NAME VALUE, got {line.strip()!r}")
        name, raw = parts
        try:
            value = float(raw)
        except ValueError:
            raise BadValue(f"--param-file {p}:{n}: {name}'s value {raw!r} is not a number") from None
        spec = specs.get(name)
        if spec is None:
            skipped.append(name)
            continue
        if not math.isfinite(value) or not spec.lo <= value <= spec.hi:
            raise BadValue(f"--param-file {p}:{n}: {name} must be in [{spec.lo:g}, {spec.hi:g}], got {raw}")
        values[name] = value
    return values, skipped


def write(path: str | Path, values: dict[str, float], header: list[str]) -> Path:
    """Write ``values`` under ``header`` (comment lines), atomically."""
    p = Path(path)
    tmp = p.with_name(p.name + ".tmp")
    lines = [f"# {h}" for h in header] + [f"{k} {v:.6g}" for k, v in values.items()]
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(p)
    return p
