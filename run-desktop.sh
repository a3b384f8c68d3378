#!/usr/bin/env bash
# Starts the desktop app, installing the one system library its build needs on Linux
# (libudev, for gamepads) when missing. Usage: ./run-desktop.sh [APP OPTIONS]
set -euo pipefail
cd "$(dirname "$0")"
source ./tools.sh
if [ "$(uname -s)" = Linux ]; then
  apt_install $(missing_desktop_packages)
fi
exec cargo run --release -- "$@"
