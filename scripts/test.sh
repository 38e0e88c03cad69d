#!/usr/bin/env bash
# Run the test suite (assumes scripts/install.sh ran). pytest's exit code 5 (no tests
# collected) is a failure here: a suite that runs nothing proves nothing.
set -uo pipefail
cd "$(dirname "$0")/.."
VENV=${SAFESTEP_VENV:-.venv}
"$VENV/bin/ruff" check . || exit 1
"$VENV/bin/python" -m pytest "$@"
rc=$?
if [ "$rc" -eq 5 ]; then
  echo "pytest collected no tests" >&2
  exit 1
fi
exit "$rc"
