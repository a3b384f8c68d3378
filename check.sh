#!/usr/bin/env bash
# Runs every check CI runs, installing what a fresh machine lacks. Usage: ./check.sh
set -euo pipefail
cd "$(dirname "$0")"
source ./tools.sh
# wgpu's Vulkan loader (lavapipe in the UI tests) wants one.
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"

# Each step says how long the run has taken so far (CI's budget is an hour).
step() { printf '\n==> %s (at %dm%02ds)\n' "$*" $((SECONDS / 60)) $((SECONDS % 60)); }

step "tools"
install_rust_tools
install_system_packages
install_wasm_opt

step "format"
cargo fmt --check

step "clippy (also compiles the benchmarks)"
cargo clippy --all-targets -- -D warnings
# Without the app: the library and the command line alone. With --all-targets the dev-dependencies
# (egui_kittest, so eframe and wgpu) would be checked again under other features: 5.6 min.
cargo clippy --no-default-features --lib --bins -- -D warnings
cargo clippy --target wasm32-unknown-unknown --bins --lib -- -D warnings

# Without the app the tests would be the tests below a second time.
step "tests (everything, UI tests on lavapipe)"
cargo test

step "web build"
trunk build --release

step "end to end: browser and native window"
tests/e2e/run.sh

step "all checks passed"
