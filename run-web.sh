#!/usr/bin/env bash
# Starts the web app on http://127.0.0.1:8080, installing the wasm target, trunk and
# wasm-bindgen-cli when missing. Usage: ./run-web.sh
set -euo pipefail
cd "$(dirname "$0")"
source ./tools.sh
install_rust_tools
command -v npm > /dev/null || install_system_packages
install_wasm_opt
exec trunk serve --release
