"""Scenario files as tables: TOML, with a ``base`` scenario merged in. Both sides read them.

The twin reads every section but ``[world]``; the radio world behind the wire reads
``[world]`` and the few shared sections it needs (users, area, UAV height and hangar,
channel). Only the reading is shared here, never the meaning: each side validates its own.

``base = "paper"`` names a scenario beside the file (``paper.toml`` in the same folder), or
one in ``packaged`` (the folder of packaged scenarios); a ``.toml`` base is a path relative
to the file. Tables merge key by key, at most 8 deep.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

from .errors import BadValue


class ScenarioFileError(BadValue):
    """A scenario file cannot be read, or its ``base`` chain is wrong; the message names it."""


def _merged(data: dict, name: str, here: Path | None, packaged: Path | None, depth: int) -> dict:
    """``data`` over its ``base`` scenario's tables (recursively)."""
    base = data.pop("base", None)
    if base is None:
        return data
    if not isinstance(base, str):
        raise ScenarioFileError(f"scenario {name}: base must be a scenario name or path, got {base!r}")
    if depth >= 8:
        raise ScenarioFileError(f"scenario {name}: base chain deeper than 8 (a cycle?)")
    if here is not None and base.endswith(".toml"):
        base = str(here / base)
    elif here is not None and (here / f"{base}.toml").is_file():
        base = str(here / f"{base}.toml")
    under = read_tables(base, packaged, depth + 1)[1]
    for sec, table in data.items():
        if isinstance(table, dict) and isinstance(under.get(sec), dict):
            under[sec] = {**under[sec], **table}
        else:
            under[sec] = table
    return under


def packaged_names(packaged: Path | None) -> list[str]:
    return sorted(p.stem for p in packaged.glob("*.toml")) if packaged is not None and packaged.is_dir() else []


def resolve(name_or_path: str | Path, packaged: Path | None) -> Path:
    """The file a scenario name or path means (a name: ``packaged/<name>.toml``)."""
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        return path
    if packaged is not None and (packaged / f"{name_or_path}.toml").is_file():
        return packaged / f"{name_or_path}.toml"
    names = ", ".join(packaged_names(packaged)) or "none found"
    raise ScenarioFileError(f"no scenario named {str(name_or_path)!r} (packaged: {names}; or give a .toml path)")


def read_tables(name_or_path: str | Path, packaged: Path | None = None, depth: int = 0) -> tuple[str, dict]:
    """(name, tables with any base merged in) of a scenario name or TOML file."""
    path = resolve(name_or_path, packaged)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ScenarioFileError(f"cannot read scenario {path}: {exc.strerror}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioFileError(f"scenario {path.stem}: not valid TOML: {exc}") from None
    users = data.get("users")
    if isinstance(users, dict) and isinstance(users.get("positions"), str) and users["positions"]:
        users["positions"] = str((path.parent / users["positions"]).resolve())  # relative to the file that names it
    return path.stem, _merged(data, path.stem, path.parent, packaged, depth)


def uniform_users(count: int, seed: int, size_m: tuple[float, float]):
    """(N, 2) user positions, drawn uniformly over the area from ``seed`` (``user_layout``'s
    default layout, which the twin and the world behind the wire share)."""
    from .user_layout import uniform

    return uniform(count, seed, size_m)
