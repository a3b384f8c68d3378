#!/usr/bin/env bash
# Measures the native app's CPU time per frame (logic + UI + plots + simulation + the 3D
# view's scene building; the 3D upload and encoding separately; not the GPU), the frame
# interval and how fast the shown time moves, at 1280×800 under Xvfb (lavapipe: lean drawing),
# with a full 20 s history in every plot and a 20 s trail: at 1× and 10× speed, drawn full,
# beside the floor (eframe + wgpu drawing one label, lean and full), while scrubbing the
# timeline over that history, and while the benchmark sweep (20 × 20 runs of 20 s, RBF off)
# runs on worker threads.
# Usage: scripts/frame-timing.sh   (builds the release binary first)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release
bin=target/release/sphere-lab
# The corrected figs. 4–7 preset, lengthened to 300 s so that it keeps running at 10× to the last frame.
fragment=$("$bin" preset fig4-7-corrected | /usr/bin/python3 -c '
import base64, json, sys
s = json.load(sys.stdin); s["duration_secs"] = 300.0
print("scenario=" + base64.urlsafe_b64encode(json.dumps(s).encode()).decode().rstrip("="))')
Xvfb :98 -screen 0 1280x800x24 -nolisten tcp > /dev/null 2>&1 &
xvfb=$!
trap 'kill $xvfb 2>/dev/null || true' EXIT
sleep 1
for speed in 1 10; do
  DISPLAY=:98 XDG_RUNTIME_DIR=$(mktemp -d) "$bin" --fresh --link "$fragment" --play --warm-start 20 \
    --speed "$speed" --quit-after-frames 300 --frame-timing
done
echo "drawn full (as on a GPU; auto draws lean on a software renderer such as lavapipe):"
DISPLAY=:98 XDG_RUNTIME_DIR=$(mktemp -d) "$bin" --fresh --link "$fragment" --play --warm-start 20 \
  --rendering full --quit-after-frames 300 --frame-timing
for look in lean full; do
  echo "the floor: eframe + wgpu alone drawing one label, $look:"
  DISPLAY=:98 XDG_RUNTIME_DIR=$(mktemp -d) "$bin" --fresh --render-floor --rendering "$look" \
    --quit-after-frames 300 --frame-timing | grep interval
done
echo "while scrubbing the timeline over the 20 s history (a new instant every frame):"
DISPLAY=:98 XDG_RUNTIME_DIR=$(mktemp -d) "$bin" --fresh --link "$fragment" --warm-start 20 \
  --scrub --quit-after-frames 300 --frame-timing
echo "while the benchmark sweep runs (Gain sweep tab):"
DISPLAY=:98 XDG_RUNTIME_DIR=$(mktemp -d) "$bin" --fresh --preset fig4-7-corrected --start-sweep rbf-off \
  --quit-after-frames 150 --frame-timing
