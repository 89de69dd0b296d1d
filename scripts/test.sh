#!/usr/bin/env bash
# The whole test suite: sets up .venv, then runs pytest. Extra arguments go to pytest
# (e.g. `scripts/test.sh -m slow` for the long sweeps).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup_env.sh"
cd "$root"
# the tests train one run at a time, so torch may take both cores (the default of 1 is for
# runs side by side: README, "Threads"); a value already set wins
export MAVTWIN_THREADS="${MAVTWIN_THREADS:-2}"
exec "$root/.venv/bin/python" -m pytest "$@"
