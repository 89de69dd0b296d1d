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
  "$venv/bin/python" -m pip install -q -e "$root[test]"
  # MAVProxy is an independent ground station for the integration tests. Its declared
  # dependencies include GUI stacks a headless run never loads, so it goes in without them.
  "$venv/bin/python" -m pip install -q --no-deps "MAVProxy==1.8.75"
  touch "$stamp"
fi
