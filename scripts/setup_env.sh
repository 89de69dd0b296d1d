#!/usr/bin/env bash
# Create (or update) the project-local virtual environment in .venv. Idempotent and quick
# when nothing changed: it re-installs only when pyproject.toml is newer than the last run.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="$root/.venv"
stamp="$venv/.installed"
py="${PYTHON:-python3}"

if [ ! -x "$venv/bin/python" ]; then
  "$py" -m venv "$venv"
fi
if [ ! -f "$stamp" ] || [ "$root/pyproject.toml" -nt "$stamp" ] || [ "$0" -nt "$stamp" ]; then
  "$venv/bin/python" -m pip install -q --upgrade pip
  # Pinned first: the CPU wheel of this exact version; a looser spec pulls a multi-GB CUDA build.
  "$venv/bin/python" -m pip install -q "torch==2.13.0"
  # ray: the extra the Ray test needs (a local head in a private network namespace)
  "$venv/bin/python" -m pip install -q -e "$root[test,ray]"
  # MAVProxy is an independent ground station for the integration tests. Its declared
  # dependencies include GUI stacks a headless run never loads, so it goes in without them.
  "$venv/bin/python" -m pip install -q --no-deps "MAVProxy==1.8.75"
  # fasttlogparser, an independent C++ .tlog parser the log tests cross-check against, is
  # built from source (~30 s); without a compiler its check is skipped, nothing else is.
  "$venv/bin/python" -m pip install -q "scikit-build-core==1.2.0" "pybind11==3.1.0" &&
    "$venv/bin/python" -m pip install -q --no-build-isolation "fasttlogparser==1.1.1" ||
    echo "setup_env: fasttlogparser did not build; tests/test_tlog.py skips its cross-check" >&2
  touch "$stamp"
fi
