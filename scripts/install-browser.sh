#!/usr/bin/env bash
# Debian's Chromium for the dashboard's browser tests: Playwright drives it through
# executable_path=/usr/bin/chromium, so no browser build is downloaded. Idempotent; the
# browser tests call it themselves when /usr/bin/chromium is missing (e.g. on a fresh CI box).
set -euo pipefail
if [ -x /usr/bin/chromium ]; then exit 0; fi
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null; then SUDO="sudo"; else
    echo "install-browser: need root (or sudo) to apt-get install chromium" >&2
    exit 1
  fi
fi
export DEBIAN_FRONTEND=noninteractive
echo "install-browser: installing Debian's chromium (about a minute)"
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends chromium fonts-dejavu-core >/dev/null
/usr/bin/chromium --version 2>/dev/null || true
