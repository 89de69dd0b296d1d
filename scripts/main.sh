#!/usr/bin/env bash
# The main job: sets up .venv, then runs it. Until the trainer lands this launches a
# 4-vehicle simulated fleet, flies a square per vehicle over MAVLink and prints a summary.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup_env.sh"
exec "$root/.venv/bin/mavtwin" demo "$@"
