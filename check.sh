#!/usr/bin/env bash
# Runs every check CI runs, installing what a fresh machine lacks. Usage: ./check.sh
set -euo pipefail
cd "$(dirname "$0")"

step() { printf '\n==> %s\n' "$*"; }

step "toolchain"
for component in rustfmt clippy; do
  rustup component list --installed 2>/dev/null | grep -q "^$component" || rustup component add "$component"
done

step "format"
cargo fmt --check

step "clippy (core)"
cargo clippy --all-targets --no-default-features -- -D warnings

step "tests (core)"
cargo test --no-default-features

step "benchmarks build"
cargo bench --no-default-features --no-run

step "all checks passed"
