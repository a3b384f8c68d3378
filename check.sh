#!/usr/bin/env bash
# Runs every check CI runs, installing what a fresh machine lacks. Usage: ./check.sh
#
# Each crate is compiled once per target: clippy lints Sphere Lab's own crates while the tests
# and the web build compile them (clippy-driver as the workspace's compiler wrapper), instead of
# a separate `cargo clippy` that would check every dependency a second time. trunk and
# wasm-bindgen-cli, needed only by the web build, compile meanwhile in the background.
set -euo pipefail
cd "$(dirname "$0")"
source ./tools.sh
# wgpu's Vulkan loader (lavapipe in the UI tests) wants one.
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"

# Each step says how long the run has taken so far.
step() { printf '\n==> %s (at %dm%02ds)\n' "$*" $((SECONDS / 60)) $((SECONDS % 60)); }

step "tools"
install_rust_components
install_system_packages
install_wasm_opt
web_tools_log=$(mktemp)
install_web_tools > "$web_tools_log" 2>&1 &
web_tools=$!
trap 'kill $web_tools 2>/dev/null || true' EXIT

step "format"
cargo fmt --check

# From here on the workspace's crates are compiled by clippy-driver with warnings denied.
lint_while_compiling

step "build and lint: native, all targets (the benchmarks too)"
cargo test --all-targets --no-run
step "build and lint: the library and the command line without the app"
cargo build --no-default-features --lib --bins

step "tests (everything, UI tests on lavapipe)"
cargo test

step "web build (and its lint for wasm)"
wait $web_tools || { cat "$web_tools_log"; echo "installing trunk or wasm-bindgen-cli failed"; exit 1; }
trunk build --release

step "end to end: browser and native window"
tests/e2e/run.sh

step "all checks passed"
