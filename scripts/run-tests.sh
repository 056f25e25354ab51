#!/usr/bin/env bash
# Run the whole test suite in .venv (prepared by scripts/setup-venv.sh).
# Extra arguments are passed to pytest, e.g. ./scripts/run-tests.sh -x -k flake8
set -euo pipefail

repo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo_root"

bash scripts/setup-venv.sh

# Keep DDS discovery on this machine and isolate concurrent runs.
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$((1 + $$ % 100))}"
export AMENT_PREFIX_PATH="${AMENT_PREFIX_PATH:-$repo_root/.venv}"
export MPLBACKEND=Agg

tmp="$(mktemp -d "${TMPDIR:-/tmp}/rrr-tests.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT
export ROS_LOG_DIR="$tmp/ros_log"
export ROS_HOME="$tmp/ros_home"

echo "run-tests: ROS_DOMAIN_ID=$ROS_DOMAIN_ID ROS_AUTOMATIC_DISCOVERY_RANGE=$ROS_AUTOMATIC_DISCOVERY_RANGE"
# pytest exits 5 when it collected no test; that is non-zero and so a failure.
# --basetemp: tmp_path directories go to this run's temp dir, removed on exit
# (a --basetemp given in "$@" comes later and wins).
status=0
.venv/bin/python -m pytest --basetemp="$tmp/pytest" test/ "$@" || status=$?
exit "$status"
