#!/usr/bin/env bash
# The README's main command: set-up (scripts/setup.sh), then the suite's main
# job on its default scenario; outputs land in output/ (FFSR_OUTPUT_DIR).
#
#   scripts/run_main.sh [args...]     extra arguments go to the main job
#
# Runs the first of these that exists:
#   1. ffsr_ws/install/ffsr_nodes/lib/ffsr_nodes/run_demo   the full ROS pipeline
#   2. ffsr_compare (python -m ffsr_core.report)           the library pipeline
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh"
# shellcheck source=scripts/env.sh
. "$ROOT/scripts/env.sh"
cd "$ROOT"
mkdir -p "$FFSR_OUTPUT_DIR"

# A ROS_DOMAIN_ID of its own (unless one is set), so that two main jobs, or a
# main job and a test session, on this machine never see each other's nodes. The
# flock is held by the main job (fd 8 is inherited) for as long as it runs; the
# test fixtures take their ids from the same pool.
if [ -z "${ROS_DOMAIN_ID:-}" ] && command -v flock >/dev/null 2>&1; then
  lockdir="${TMPDIR:-/tmp}/ffsr-ros-domain-locks"
  mkdir -p "$lockdir"
  for id in $(shuf -i 101-199); do
    exec 8>"$lockdir/$id.lock"
    if flock -n 8; then export ROS_DOMAIN_ID="$id"; break; fi
    exec 8>&-
  done
fi
echo "ffsr: ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-0}, outputs in ${FFSR_OUTPUT_DIR#"$ROOT"/}/"

# True when the module exists; a module that exists but fails to import shows its error.
has_module() {
  python -c "
import importlib.util, sys
try:
    found = importlib.util.find_spec('$1') is not None
except ModuleNotFoundError:
    found = False
sys.exit(0 if found else 1)"
}

RUN_DEMO="$FFSR_WS/install/ffsr_nodes/lib/ffsr_nodes/run_demo"
COMPARE="$FFSR_WS/install/ffsr_core/lib/ffsr_core/ffsr_compare"
# An entry-point script exists as soon as setup.py names it; the module may not yet.
if [ -x "$RUN_DEMO" ] && has_module ffsr_nodes.run_demo; then
  exec "$RUN_DEMO" "$@"
elif has_module ffsr_core.report; then
  if [ -x "$COMPARE" ]; then
    exec "$COMPARE" "$@"
  fi
  exec python -m ffsr_core.report "$@"
fi
echo "ffsr: the pipeline is not built yet: neither ffsr_nodes.run_demo nor ffsr_core.report exists" >&2
exit 1
