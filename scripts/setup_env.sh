#!/usr/bin/env bash
# Create (or update) the project-local virtual environment in .venv. Idempotent and quick
# when nothing changed: it re-installs only when pyproject.toml or this script is newer than
# the last install of the same extras.
#   MAVTWIN_EXTRAS: the package extras to install (default "test"; scripts/test.sh adds
#   "ray" when it runs the slow tests, the only ones that need Ray: about 30 s of setup
#   that the default run and the main job do not pay).
#   MAVTWIN_TORCH_INDEX: a package index to take torch from first (PyTorch's CPU wheel index,
#   on a machine whose default index would give the multi-GB CUDA build); unset: the
#   default index and any local wheel directory pip is given.
#   PYTHON: the interpreter to make .venv with (default python3; Debian and Ubuntu need
#   their python3-venv package for it).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="$root/.venv"
extras="${MAVTWIN_EXTRAS:-test}"
stamp="$venv/.installed-${extras//,/-}"
py="${PYTHON:-python3}"

if [ ! -x "$venv/bin/python" ]; then
  "$py" -m venv "$venv" || { echo "setup_env: '$py -m venv' failed: on Debian and Ubuntu install python3-venv, or name another interpreter with PYTHON=" >&2; exit 1; }
fi
if [ ! -f "$stamp" ] || [ "$root/pyproject.toml" -nt "$stamp" ] || [ "$0" -nt "$stamp" ]; then
  # (no pip upgrade: the pip that Python >= 3.11 brings does editable installs, and the
  # upgrade was 4-5 s of every fresh setup)
  # One resolve for all of it. torch is pinned to the CPU wheel of this exact version; the
  # package's own looser range would pull a multi-GB CUDA build. scikit-build-core and
  # pybind11 are fasttlogparser's build tools (below).
  if [ -n "${MAVTWIN_TORCH_INDEX:-}" ]; then  # the CPU build, from the index named, before the rest resolves
    "$venv/bin/python" -m pip install -q --no-compile --index-url "$MAVTWIN_TORCH_INDEX" "torch==2.13.0"
  fi
  "$venv/bin/python" -m pip install -q --no-compile "torch==2.13.0" -e "$root[$extras]" "scikit-build-core==1.2.0" "pybind11==3.1.0"
  # MAVProxy is an independent ground station for the integration tests. Its declared
  # dependencies include GUI stacks a headless run never loads, so it goes in without them.
  "$venv/bin/python" -m pip install -q --no-compile --no-deps "MAVProxy==1.8.75"
  # fasttlogparser, an independent C++ .tlog parser the log tests cross-check against, is
  # built from source (~30 s); without a compiler its check is skipped, nothing else is.
  "$venv/bin/python" -m pip install -q --no-compile --no-build-isolation "fasttlogparser==1.1.1" ||
    echo "setup_env: fasttlogparser did not build; tests/test_tlog.py skips its cross-check" >&2
  # Byte-compile once, on every core: pip compiles one file after another (about a minute of
  # a fresh setup, torch most of it), and where PYTHONDONTWRITEBYTECODE is set nothing else
  # ever writes the .pyc files. As in pip's own step, a file that does not compile (a
  # template, a fixture for another Python) stays source only.
  "$venv/bin/python" -m compileall -qq -j 0 "$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')" || true
  touch "$stamp"
fi
