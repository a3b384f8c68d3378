# Installs what building, running and testing Sphere Lab needs, when it is missing.
# Sourced by ./check.sh, ./run-web.sh and ./run-desktop.sh. Versions fit together (see the README).

TRUNK_VERSION=0.21.14
WASM_BINDGEN_VERSION=0.2.130
# wasm-opt from binaryen's npm package (binaryen compiled to WebAssembly, run by node): the
# registry serves it, and Debian's binaryen 108 miscompiles the module. Trunk.toml names it.
BINARYEN_VERSION=132.0.0

# The tools are built for a short build, not for speed (no LTO, many codegen units, opt-level 1),
# into one target directory so that the crates they share compile once. Without default features
# they leave out what downloads tools (TLS, update checks): Trunk.toml has trunk offline.
install_tool() {
  env -u RUSTC_WORKSPACE_WRAPPER CARGO_TARGET_DIR="$PWD/.tools/cargo-target" \
    CARGO_PROFILE_RELEASE_LTO=false CARGO_PROFILE_RELEASE_CODEGEN_UNITS=16 CARGO_PROFILE_RELEASE_OPT_LEVEL=1 \
    cargo install --no-default-features "$@"
}

install_rust_components() {
  for component in rustfmt clippy; do
    rustup component list --installed 2>/dev/null | grep -q "^$component" || rustup component add "$component"
  done
  rustup target list --installed | grep -q '^wasm32-unknown-unknown$' || rustup target add wasm32-unknown-unknown
}

# trunk and wasm-bindgen-cli, for the web build.
install_web_tools() {
  if ! trunk --version 2>/dev/null | grep -q "$TRUNK_VERSION"; then
    install_tool --locked "trunk@$TRUNK_VERSION"
  fi
  if ! wasm-bindgen --version 2>/dev/null | grep -q "$WASM_BINDGEN_VERSION"; then
    # Without --locked: its lock file pins a crate the registry no longer serves.
    install_tool "wasm-bindgen-cli@$WASM_BINDGEN_VERSION"
  fi
}

install_rust_tools() {
  install_rust_components
  install_web_tools
}

# Makes clippy-driver the compiler of the workspace's own crates, with warnings denied: every
# later cargo command (and trunk's) lints them as it compiles them. Dependencies are compiled by
# rustc as usual.
lint_while_compiling() {
  RUSTC_WORKSPACE_WRAPPER=$(rustup which clippy-driver)
  export RUSTC_WORKSPACE_WRAPPER
  export CLIPPY_ARGS="-D__CLIPPY_HACKERY__warnings__CLIPPY_HACKERY__"
}

# Installs binaryen's wasm-opt under .tools/ when missing and puts it first on PATH, where
# trunk finds it (needs node and npm: install_system_packages).
install_wasm_opt() {
  local dir="$PWD/.tools/binaryen"
  if ! "$dir/node_modules/.bin/wasm-opt" --version 2>/dev/null | grep -q "version ${BINARYEN_VERSION%%.*}"; then
    npm install --prefix "$dir" --no-audit --no-fund --silent "binaryen@$BINARYEN_VERSION"
  fi
  export PATH="$dir/node_modules/.bin:$PATH"
}

# The desktop build's one system library: libudev, through which gilrs finds gamepads on
# Linux (its headers and pkg-config file).
missing_desktop_packages() {
  pkg-config --exists libudev 2> /dev/null || echo "pkg-config libudev-dev"
}

install_system_packages() {
  local missing=($(missing_desktop_packages))
  command -v chromium > /dev/null || missing+=(chromium)
  command -v Xvfb > /dev/null || missing+=(xvfb)
  command -v import > /dev/null || missing+=(imagemagick)
  command -v curl > /dev/null || missing+=(curl)
  command -v brotli > /dev/null || missing+=(brotli)
  command -v node > /dev/null || missing+=(nodejs npm)
  [ -e /usr/share/vulkan/icd.d/lvp_icd.x86_64.json ] || [ -n "$(ls /usr/share/vulkan/icd.d/lvp_icd*.json 2>/dev/null)" ] || missing+=(mesa-vulkan-drivers)
  [ -n "$(ls /usr/lib/x86_64-linux-gnu/dri/swrast_dri.so 2>/dev/null)" ] || missing+=(libgl1-mesa-dri)
  apt_install "${missing[@]}"
}

# Installs Debian packages (as root, or through sudo).
apt_install() {
  [ $# -gt 0 ] || return 0
  local sudo=()
  [ "$(id -u)" -eq 0 ] || sudo=(sudo)
  "${sudo[@]}" apt-get update
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y "$@"
}
