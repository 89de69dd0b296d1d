"""The reference figures, kept on disk: a scenario's bound and planners cost seconds each, and
``mavtwin report``, ``mavtwin scenario``, the trainer and the tests ask for the same ones again.

``@disk_cached`` keeps a pure function's result in ``MAVTWIN_CACHE_DIR`` (default
``~/.cache/mavtwin``), under a key made of the function, its arguments (a scenario by its
content, its file's bytes included, so a changed ``[world]`` is a new key) and the code's
version (a hash of every source file the figures come from). So an edit to the model, or
another scenario, never reads an old figure. Files are written whole (a temporary file,
then a rename), so two processes at once, or a crash, never leave half of one. A file that
does not load is recomputed and replaced. Where the directory cannot be written, nothing is
kept, and nothing fails. ``MAVTWIN_CACHE_DIR=off`` turns it off.
"""

from __future__ import annotations

import functools
import hashlib
import os
import pickle
import tempfile
from dataclasses import fields, is_dataclass
from pathlib import Path

_ROOT = Path(__file__).resolve().parents[2]
SOURCES = ("mavtwin/model", "mavtwin/oracle/truth.py", "sim_vehicles/world")
"""Where the cached figures' code lives: any change there is a new key."""


@functools.lru_cache(maxsize=1)
def code_version() -> str:
    h = hashlib.sha256()
    for entry in SOURCES:
        path = _ROOT / entry
        for f in sorted(path.rglob("*.py")) if path.is_dir() else [path]:
            h.update(f.relative_to(_ROOT).as_posix().encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:16]


def cache_dir() -> Path | None:
    raw = os.environ.get("MAVTWIN_CACHE_DIR")
    if raw == "off":
        return None
    base = Path(raw) if raw else Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "mavtwin"
    return base / "reference"


def _token(value) -> str:
    """A stable text for an argument: a dataclass by its fields, a file by its bytes."""
    if isinstance(value, Path):
        return hashlib.sha256(value.read_bytes()).hexdigest() if value.is_file() else str(value)
    if is_dataclass(value):
        return type(value).__name__ + "(" + ",".join(f"{f.name}={_token(getattr(value, f.name))}" for f in fields(value)) + ")"
    return repr(value)


def disk_cached(fn):
    """``fn``'s results kept on disk by argument content and code version (see the module)."""
    name = f"{fn.__module__}.{fn.__qualname__}"

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        where = cache_dir()
        if where is None:
            return fn(*args, **kwargs)
        key = hashlib.sha256("|".join([name, code_version(), *map(_token, args),
                                       *(f"{k}={_token(v)}" for k, v in sorted(kwargs.items()))]).encode()).hexdigest()
        path = where / f"{fn.__name__}-{key[:32]}.pkl"
        try:
            return _frozen(pickle.loads(path.read_bytes()))
        except Exception:  # absent, or damaged: computed anew
            pass
        result = fn(*args, **kwargs)
        _store(where, path, result)
        return result

    return wrapper


def _store(where: Path, path: Path, result) -> None:
    tmp = None
    try:
        where.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=where, delete=False, suffix=".tmp") as f:
            tmp = f.name
            f.write(pickle.dumps(result, protocol=pickle.HIGHEST_PROTOCOL))
        os.replace(tmp, path)
        tmp = None
    except OSError:  # a read-only home: no cache, no failure
        pass
    finally:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)


def _frozen(obj):
    """As the function returns it: its arrays read-only (the in-process cache shares them)."""
    import numpy as np

    if isinstance(obj, np.ndarray):
        obj.setflags(write=False)
    elif is_dataclass(obj):
        for f in fields(obj):
            _frozen(getattr(obj, f.name))
    elif isinstance(obj, (list, tuple)):
        for x in obj:
            _frozen(x)
    elif isinstance(obj, dict):
        for x in obj.values():
            _frozen(x)
    return obj
