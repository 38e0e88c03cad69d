#!/usr/bin/env bash
# Install safestep and everything it needs into ./.venv (idempotent; quick when already done).
#
# Why a script and not one `pip install`: three packages must be installed without their
# declared dependencies (safety-gymnasium pins pygame 2.1.0, which has no Python 3.11 wheel;
# gymnasium-robotics pins numpy<1.24; omnisafe pins pandas 2.0.3), and torch must be the
# CPU build 2.13.0 (plain `torch` resolves to a multi-GB CUDA build).
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3.11}
command -v "$PYTHON" >/dev/null || PYTHON=python3
VENV=${SAFESTEP_VENV:-.venv}
STAMP="$VENV/.safestep-installed"
HASH=$(cat requirements/lock.txt scripts/install.sh pyproject.toml | sha256sum | cut -d' ' -f1)

if [ -f "$STAMP" ] && [ "$(cat "$STAMP")" = "$HASH" ]; then
  exit 0
fi
echo "safestep: installing into $VENV (first run takes about 2 minutes)"
[ -x "$VENV/bin/python" ] || "$PYTHON" -m venv "$VENV"
PIP="$VENV/bin/python -m pip --disable-pip-version-check -q"
$PIP install --upgrade pip
$PIP install torch==2.13.0
$PIP install -r requirements/lock.txt
# moviepy pins pillow<12 but works with the locked pillow; omnisafe imports it via gymnasium.
$PIP install --no-deps safety-gymnasium==1.0.0 gymnasium-robotics==1.2.2 omnisafe==0.5.0 moviepy==2.2.1
$PIP install --no-deps -e .
echo "$HASH" > "$STAMP"
echo "safestep: installed ($("$VENV/bin/python" -c 'import torch, zenoh, fastapi; print("torch", torch.__version__)'))"
