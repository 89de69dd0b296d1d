#!/usr/bin/env bash
# The main job: sets up .venv, then trains K=2 physical + 2 virtual UAVs at delta=0.8,
# flies the trained policy in the physical space over MAVLink (4 simulated vehicles,
# lockstep) and writes runs/main/report.md. Extra arguments go to `mavtwin main`.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup_env.sh"
cd "$root"
exec "$root/.venv/bin/mavtwin" main "$@"
