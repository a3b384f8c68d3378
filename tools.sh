# Installs what building, running and testing Sphere Lab needs, when it is missing.
# Sourced by ./check.sh and ./run-web.sh. Versions fit together (see the README).

TRUNK_VERSION=0.21.14
WASM_BINDGEN_VERSION=0.2.130
# wasm-opt from binaryen's npm package (binaryen compiled to WebAssembly, run by node): the
# registry serves it, and Debian's binaryen 108 miscompiles the module. Trunk.toml names it.
BINARYEN_VERSION=132.0.0

# The tools are built for a short build, not for speed: trunk's own release profile (fat LTO,
# one codegen unit) took 12.8 min to build here, this 8.4 min. Without default features they
# leave out what downloads tools (TLS, update checks): Trunk.toml has trunk offline.
install_tool() {
  CARGO_PROFILE_RELEASE_LTO=false CARGO_PROFILE_RELEASE_CODEGEN_UNITS=16 CARGO_PROFILE_RELEASE_OPT_LEVEL=1 \
    cargo install --no-default-features "$@"
}

install_rust_tools() {
  for component in rustfmt clippy; do
    rustup component list --installed 2>/dev/null | grep -q "^$component" || rustup component add "$component"
  done
  rustup target list --installed | grep -q '^wasm32-unknown-unknown$' || rustup target add wasm32-unknown-unknown
  if ! trunk --version 2>/dev/null | grep -q "$TRUNK_VERSION"; then
    install_tool --locked "trunk@$TRUNK_VERSION"
  fi
  if ! wasm-bindgen --version 2>/dev/null | grep -q "$WASM_BINDGEN_VERSION"; then
    # Without --locked: its lock file pins a crate the registry no longer serves.
    install_tool "wasm-bindgen-cli@$WASM_BINDGEN_VERSION"
  fi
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

install_system_packages() {
  local missing=()
  command -v chromium > /dev/null || missing+=(chromium)
  command -v Xvfb > /dev/null || missing+=(xvfb)
  command -v import > /dev/null || missing+=(imagemagick)
  command -v curl > /dev/null || missing+=(curl)
  command -v brotli > /dev/null || missing+=(brotli)
  command -v node > /dev/null || missing+=(nodejs npm)
  [ -e /usr/share/vulkan/icd.d/lvp_icd.x86_64.json ] || [ -n "$(ls /usr/share/vulkan/icd.d/lvp_icd*.json 2>/dev/null)" ] || missing+=(mesa-vulkan-drivers)
  [ -n "$(ls /usr/lib/x86_64-linux-gnu/dri/swrast_dri.so 2>/dev/null)" ] || missing+=(libgl1-mesa-dri)
  if [ ${#missing[@]} -gt 0 ]; then
    apt-get update
    DEBIAN_FRONTEND=noninteractive apt-get install -y "${missing[@]}"
  fi
}
