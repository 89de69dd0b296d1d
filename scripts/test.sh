#!/usr/bin/env bash
# The whole test suite: sets up .venv, then runs pytest. Extra arguments go to pytest
# (e.g. `scripts/test.sh -m slow` for the long sweeps).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# the slow tests include the Ray cluster test: only then is Ray installed ("not slow" is
# the default run's own selection)
case " $* " in
  *"not slow"*) ;;
  *slow*) MAVTWIN_EXTRAS="${MAVTWIN_EXTRAS:-test,ray}" ;;
esac
export MAVTWIN_EXTRAS="${MAVTWIN_EXTRAS:-test}"
"$root/scripts/setup_env.sh"
cd "$root"
# two pytest workers, one per core (pytest-xdist): the suite is mostly integration tests
# that wait on sockets and simulated time, so two at once took 6 min 45 s to 3 min 45 s.
# Each worker's torch then gets one thread (docs/speed.md, "Threads"). A later -n wins (-n 0:
# one process); a MAVTWIN_THREADS already set wins too.
export MAVTWIN_THREADS="${MAVTWIN_THREADS:-1}"
# and so does every torch a test starts outside the trainer (an Agent built directly, a child
# process): two workers of torch's default two threads each spin-wait on busy cores, which
# made a 2 s test take 40 s beside the quickstart test's five processes
export OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}"
exec "$root/.venv/bin/python" -m pytest -n 2 "$@"
