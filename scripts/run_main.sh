#!/usr/bin/env bash
# The README's main command: set-up (scripts/setup.sh), then the suite's main
# job on its default scenario; outputs land in output/ (FFSR_OUTPUT_DIR).
#
#   scripts/run_main.sh [args...]     extra arguments go to run_demo (--help)
#
# The main job is ffsr_ws/install/ffsr_nodes/lib/ffsr_nodes/run_demo: the whole ROS
# pipeline as separate processes, then the table, the figures and the bag.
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
  for id in $(shuf -i 1-101); do  # ROS 2's safe ids, as the tests (not 0: the default)
    exec 8>"$lockdir/$id.lock"
    if flock -n 8; then export ROS_DOMAIN_ID="$id"; break; fi
    exec 8>&-
  done
fi
echo "ffsr: ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-0}, outputs in ${FFSR_OUTPUT_DIR#"$ROOT"/}/"

exec "$FFSR_WS/install/ffsr_nodes/lib/ffsr_nodes/run_demo" "$@"
